#version 450
#extension GL_GOOGLE_include_directive : require
#include "post_common.glsl"
layout(input_attachment_index = 0, set = 0, binding = 0) uniform subpassInput resolved;
layout(push_constant) uniform Push { layout(offset = 16) vec2 size; } pc;
layout(location = 0) out vec4 out_colour;
void main() {
    vec4 c = subpassLoad(resolved);
    out_colour = post_effect(c, gl_FragCoord.xy, pc.size);
}
