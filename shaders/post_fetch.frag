#version 450
#extension GL_GOOGLE_include_directive : require
#include "post_common.glsl"
layout(set = 0, binding = 0) uniform sampler2D resolved;
layout(push_constant) uniform Push { layout(offset = 16) vec2 size; } pc;
layout(location = 0) out vec4 out_colour;
void main() {
    vec4 c = texelFetch(resolved, ivec2(gl_FragCoord.xy), 0);
    out_colour = post_effect(c, gl_FragCoord.xy, pc.size);
}
