#version 410 core
// One colour everywhere (the gpu layer asks how the device encodes it into an sRGB target).
uniform vec4 u_color;
layout(location = 0) out vec4 frag_color;

void main() {
    frag_color = u_color;
}
