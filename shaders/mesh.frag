#version 450
// Lighting is baked into the texture (photogrammetry): the colour is the
// texel. Materials without a texture (a solid colour) get a headlight so
// that their faces, depth order and winding show instead of a flat
// silhouette.
layout(set = 0, binding = 0) uniform sampler2D base_colour;
layout(location = 0) in vec2 in_uv;
// The clip-space position: with the camera's projection scale it gives the
// view-space position, whose screen-space derivatives span the face.
layout(location = 1) in vec4 in_clip;
layout(location = 0) out vec4 out_colour;

// Bits of `flags`.
const uint FLIP_V = 1u;       // fault: texture V flipped
const uint SKIP_SRGB = 2u;    // fault: stored without the sRGB encode
const uint DOUBLE_SRGB = 4u;  // fault: sRGB encode applied twice
const uint HEADLIGHT = 8u;    // the material has no texture

// texel_offset: an offset of the texture coordinate in texels of the level
// sampled, for the envelopes of legal sub-texel differences (zero when
// drawing a case); draw_id: non-zero draws the flat colour of that id
// instead of the texture (the coverage pass of derived MSAA envelopes:
// which draw covers each sub-pixel, and at what depth); projection: the
// projection's x and y scale (P[0][0], P[1][1]) and its near and far
// distance.
layout(push_constant) uniform Push {
    layout(offset = 64) vec2 texel_offset;
    layout(offset = 72) uint flags;
    layout(offset = 76) uint draw_id;
    layout(offset = 80) vec4 projection;
} pc;

vec3 srgb_to_linear(vec3 c) {
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), greaterThan(c, vec3(0.04045)));
}

vec3 linear_to_srgb(vec3 c) {
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, greaterThan(c, vec3(0.0031308)));
}

// The headlight's factor: a light at the eye, the cosine between the face
// and the view ray. The derivatives of a point on the face lie in its
// plane, so their cross product is the face's normal in every pixel of it.
float headlight() {
    vec3 p = vec3(in_clip.x / pc.projection.x, in_clip.y / pc.projection.y, -in_clip.w);
    vec3 n = cross(dFdx(p), dFdy(p));
    return 0.25 + 0.75 * abs(dot(normalize(n), normalize(p)));
}

void main() {
    bool lit = (pc.flags & HEADLIGHT) != 0u;
    if (pc.draw_id != 0u) {
        // Red and green tell the draws apart; blue is the view depth across
        // the near..far range, so that a mesh folding over itself inside
        // one draw shows as a step; alpha is the headlight, so that a crease
        // between two faces of one draw shows too.
        uint h = pc.draw_id * 2654435761u;
        float depth = (in_clip.w - pc.projection.z) / (pc.projection.w - pc.projection.z);
        float shade = lit ? headlight() : 1.0;
        out_colour = vec4(unpackUnorm4x8(h ^ (h >> 13)).rg, clamp(depth, 0.0, 1.0), shade);
        return;
    }
    vec2 uv = (pc.flags & FLIP_V) != 0u ? vec2(in_uv.x, 1.0 - in_uv.y) : in_uv;
    if (pc.texel_offset != vec2(0.0)) {
        float level = floor(max(textureQueryLod(base_colour, in_uv).x, 0.0));
        uv += pc.texel_offset * exp2(level) / vec2(textureSize(base_colour, 0));
    }
    vec3 c = texture(base_colour, uv).rgb;
    if (lit) {
        c *= headlight();
    }
    if ((pc.flags & SKIP_SRGB) != 0u) {
        // The attachment's encode undoes this: the stored bytes are the
        // linear values, as a UNORM view of the attachment would store them.
        c = srgb_to_linear(c);
    } else if ((pc.flags & DOUBLE_SRGB) != 0u) {
        c = linear_to_srgb(c);
    }
    out_colour = vec4(c, 1.0);
}
