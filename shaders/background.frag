#version 450
// Writes the clear colour, so that a DONT_CARE colour load is fully overwritten.
layout(push_constant) uniform Push { layout(offset = 16) vec4 colour; } pc;
layout(location = 0) out vec4 out_colour;
void main() {
    out_colour = pc.colour;
}
