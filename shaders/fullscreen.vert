#version 450
// One triangle covering the viewport (no vertex buffer). `depth` from push
// constants: the background draw of `dont-care` sits at the far plane.
layout(push_constant) uniform Push { float depth; } pc;
void main() {
    vec2 p = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2));
    gl_Position = vec4(p * 2.0 - 1.0, pc.depth, 1.0);
}
