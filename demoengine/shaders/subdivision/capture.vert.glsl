#version 410 core
// Patch points straight to the tessellation stages (render/patches.py's capture).
in vec3 in_position;
out vec3 vs_point;

void main() {
    vs_point = in_position;
}
