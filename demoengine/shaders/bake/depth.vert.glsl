#version 410 core
// A mesh's depth seen along one direction (render/occlusion.py): positions
// through one orthographic view-projection, no fragment stage.
uniform mat4 u_view_projection;
in vec3 in_position;

void main() {
    gl_Position = u_view_projection * vec4(in_position, 1.0);
}
