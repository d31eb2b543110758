#version 410 core
// Shadow-map pass: instance positions into a light's clip space, depth only.
#include "render/instances.glsl"

in vec3 in_position;
uniform mat4 u_light_view_projection;

void main() {
    gl_Position = u_light_view_projection * instance_model() * vec4(in_position, 1.0);
}
