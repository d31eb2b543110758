#version 410 core
// The vertex stage every mesh effect shares: world position, normal,
// tangent, texture coordinates and colour for the surface, per instance.
#include "render/frame.glsl"
#include "render/instances.glsl"

in vec3 in_position;
#ifdef HAS_NORMAL
in vec3 in_normal;
#endif
#ifdef HAS_TANGENT
in vec4 in_tangent;
#endif
#ifdef HAS_TEXCOORD_0
in vec2 in_texcoord_0;
#endif
#ifdef HAS_TEXCOORD_1
in vec2 in_texcoord_1;
#endif
#ifdef HAS_COLOR_0
in vec4 in_color_0;
#endif

out vec3 v_world;
out vec3 v_normal;
out vec4 v_tangent;
out vec2 v_texcoord_0;
out vec2 v_texcoord_1;
out vec4 v_color;

void main() {
    mat4 model = instance_model();
    vec4 world = model * vec4(in_position, 1.0);
    mat3 linear = mat3(model);
    v_world = world.xyz;
#ifdef HAS_NORMAL
    v_normal = transpose(inverse(linear)) * in_normal;
#else
    v_normal = vec3(0.0);
#endif
#ifdef HAS_TANGENT
    v_tangent = vec4(linear * in_tangent.xyz, in_tangent.w);
#else
    v_tangent = vec4(0.0);
#endif
#ifdef HAS_TEXCOORD_0
    v_texcoord_0 = in_texcoord_0;
#else
    v_texcoord_0 = vec2(0.0);
#endif
#ifdef HAS_TEXCOORD_1
    v_texcoord_1 = in_texcoord_1;
#else
    v_texcoord_1 = vec2(0.0);
#endif
#ifdef HAS_COLOR_0
    v_color = in_color_0;
#else
    v_color = vec4(1.0);
#endif
    gl_Position = u_view_projection * world;
}
