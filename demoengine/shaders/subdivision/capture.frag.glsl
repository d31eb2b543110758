#version 410 core
in vec3 tes_position;
in vec3 tes_normal;
layout(location = 0) out vec4 frag_position;
layout(location = 1) out vec4 frag_normal;

void main() {
    frag_position = vec4(tes_position, 1.0);
    frag_normal = vec4(tes_normal, 0.0);
}
