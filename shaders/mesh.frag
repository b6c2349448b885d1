#version 450
// Lighting is baked into the texture (photogrammetry): the colour is the texel.
layout(set = 0, binding = 0) uniform sampler2D base_colour;
layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_colour;
// xy: an offset of the texture coordinate in texels of the level sampled,
// for the envelopes of legal sub-texel differences (zero when drawing a case);
// z: non-zero flips V (an injected fault); draw_id: non-zero draws the flat
// colour of that id instead of the texture (the coverage pass of derived
// MSAA envelopes: which draw covers each sub-pixel).
layout(push_constant) uniform Push {
    layout(offset = 64) vec3 texel_offset;
    layout(offset = 76) uint draw_id;
} pc;
void main() {
    if (pc.draw_id != 0u) {
        uint h = pc.draw_id * 2654435761u;
        out_colour = vec4(unpackUnorm4x8(h ^ (h >> 13)).rgb, 1.0);
        return;
    }
    vec2 uv = pc.texel_offset.z != 0.0 ? vec2(in_uv.x, 1.0 - in_uv.y) : in_uv;
    if (pc.texel_offset.xy != vec2(0.0)) {
        float level = floor(max(textureQueryLod(base_colour, in_uv).x, 0.0));
        uv += pc.texel_offset.xy * exp2(level) / vec2(textureSize(base_colour, 0));
    }
    out_colour = vec4(texture(base_colour, uv).rgb, 1.0);
}
