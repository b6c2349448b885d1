#version 450
// Lighting is baked into the texture (photogrammetry): the colour is the texel.
layout(set = 0, binding = 0) uniform sampler2D base_colour;
layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_colour;
void main() {
    out_colour = vec4(texture(base_colour, in_uv).rgb, 1.0);
}
