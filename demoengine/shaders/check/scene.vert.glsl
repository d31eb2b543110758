#version 410 core
// The check scene's lit pass: world position, normal and texture coordinate
// for the fragment stage, and the position in the light's clip space for the
// shadow lookup, pushed out along the normal against shadow acne.
in vec3 in_position;
in vec3 in_normal;
in vec2 in_texcoord;

uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform mat4 u_view_projection;
uniform mat4 u_light_view_projection;
uniform float u_normal_bias;

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_light_clip;

void main() {
    vec4 world = u_model * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = u_normal_matrix * in_normal;
    v_uv = in_texcoord;
    v_light_clip = u_light_view_projection * vec4(world.xyz + normalize(v_normal) * u_normal_bias, 1.0);
    gl_Position = u_view_projection * world;
}
