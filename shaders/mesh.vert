#version 450
// The textured-mesh vertex shader: position + UV in, the model-view-projection
// matrix from push constants (the per-draw transform).
layout(push_constant) uniform Push { mat4 mvp; } pc;
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec2 in_uv;
layout(location = 0) out vec2 out_uv;
layout(location = 1) out vec4 out_clip;
void main() {
    out_uv = in_uv;
    gl_Position = pc.mvp * vec4(in_pos, 1.0);
    out_clip = gl_Position;
}
