#version 410 core
// Patch points straight to the tessellation stages (render/patches.py's capture).
in vec3 in_position;
out vec4 vs_point;

void main() {
    vs_point = vec4(in_position, 1.0);
}
