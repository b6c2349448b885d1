// A deterministic colour grade + vignette that makes a wrong input visible:
// channels are swapped and scaled, and the corners darkened by position.
vec4 post_effect(vec4 c, vec2 frag, vec2 size) {
    vec2 q = frag / size - 0.5;
    float v = clamp(1.0 - dot(q, q) * 1.6, 0.0, 1.0);
    vec3 graded = vec3(c.g, c.b, c.r) * vec3(0.9, 1.0, 0.8);
    return vec4(graded * v, 1.0);
}
