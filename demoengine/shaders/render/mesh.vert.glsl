#version 410 core
// The vertex stage of every surface in every pass (colour, depth, capture):
// the deformation hook, then the instance's transform into the pass's clip
// space (the Frame block: the camera's, or a light's for a shadow map).
#include "render/frame.glsl"
#include "render/instances.glsl"
#include "render/deform.glsl"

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
#ifdef HAS_OCCLUSION
in float in_occlusion;
#endif
#ifdef HAS_CURVATURE
in float in_curvature;
#endif
#ifdef HAS_BENT_NORMAL
in vec3 in_bent_normal;   // _BENT_NORMAL: the mean unoccluded direction, baked with _OCCLUSION
#endif
#ifdef HAS_RIBBON
in float in_ribbon;   // _RIBBON: signed half width of a strand's ribbon (the strand runs along TANGENT)
#endif
#ifdef INSTANCE_ATTRIBUTES
// A static chunk (render/merging.py): vertices merged in world space (the instance's model is the
// identity), each carrying its node's per-instance parameters (at most 4 vec4s) in place of the block's.
in vec4 in_instance_0;
#if INSTANCE_SLOTS > 1
in vec4 in_instance_1;
#endif
#if INSTANCE_SLOTS > 2
in vec4 in_instance_2;
#endif
#if INSTANCE_SLOTS > 3
in vec4 in_instance_3;
#endif
#endif

#include "render/vertex_outputs.glsl"

#ifdef HAS_RIBBON
#ifndef RIBBON_MIN_PIXELS
#define RIBBON_MIN_PIXELS 1.0   // ribbons are drawn at least this wide (in the pass's pixels)
#endif
// Towards the pass's eye from world point p (render/frame.glsl's pass_eye).
vec3 towards_eye(vec3 p) {
    vec4 eye = pass_eye();
    return abs(eye.w) > 1e-6 * length(eye.xyz) ? eye.xyz / eye.w - p : eye.xyz;
}
#endif

void main() {
    vec3 position = in_position;
#ifdef HAS_NORMAL
    vec3 normal = in_normal;
#else
    vec3 normal = vec3(0.0);
#endif
#ifdef HAS_TANGENT
    vec4 tangent = in_tangent;
#else
    vec4 tangent = vec4(0.0);
#endif
    deform_vertex(position, normal, tangent);
#ifdef INSTANCE_ATTRIBUTES
    mat4 model = mat4(1.0);  // a static chunk's vertices are in world space: the transforms fold away
    mat3 normal_matrix = mat3(1.0);
#else
    mat4 model = INSTANCE.model;
    mat3 normal_matrix = INSTANCE.normal_matrix;
#endif
    vec4 world = model * vec4(position, 1.0);
#ifdef HAS_RIBBON
    // A strand's ribbon: each centreline vertex moved across the strand, square to the eye,
    // by its half width or half a pixel of the pass, whichever is more; coverage says how
    // much of the drawn width is strand (a thinner strand is a fainter pixel-wide line).
    float half_width = abs(in_ribbon) * pow(abs(determinant(mat3(model))), 1.0 / 3.0);
    mat4 rows = transpose(u_view_projection);
    float pixel_size = 2.0 * max(dot(rows[3], world), 1e-6) / max(length(rows[1].xyz) * u_frame.z, 1e-12);
    float drawn = max(half_width, RIBBON_MIN_PIXELS * 0.5 * pixel_size);
    v_ribbon_coverage = half_width / drawn;
#ifndef PASS_CAPTURE
    vec3 strand = normalize(mat3(model) * tangent.xyz);
    vec3 across = normalize(cross(strand, towards_eye(world.xyz)));
    world.xyz += across * sign(in_ribbon) * drawn;
#endif
#endif
    v_world = world.xyz;
#ifdef HAS_NORMAL
    v_normal = normal_matrix * normal;
#endif
#ifdef HAS_TANGENT
    v_tangent = vec4(mat3(model) * tangent.xyz, tangent.w);
#endif
#ifdef HAS_TEXCOORD_0
    v_texcoord_0 = in_texcoord_0;
#endif
#ifdef HAS_TEXCOORD_1
    v_texcoord_1 = in_texcoord_1;
#endif
#ifdef HAS_COLOR_0
    v_color = in_color_0;
#endif
#ifdef HAS_OCCLUSION
    v_occlusion = in_occlusion;
#endif
#ifdef HAS_BENT_NORMAL
    v_bent_normal = normal_matrix * in_bent_normal;  // baked at rest: it turns with the node, not the skin
#endif
#ifdef HAS_CURVATURE
    // Curvature is per length: the node's scale (its cube root of volume) divides it.
    v_curvature = in_curvature / pow(abs(determinant(mat3(model))), 1.0 / 3.0);
#endif
#ifdef HAS_TRANSMISSION
    v_model_scale = model_scale(model);
#endif
#if defined(INSTANCE_ATTRIBUTES)
    v_instance[0] = in_instance_0;
#if INSTANCE_SLOTS > 1
    v_instance[1] = in_instance_1;
#endif
#if INSTANCE_SLOTS > 2
    v_instance[2] = in_instance_2;
#endif
#if INSTANCE_SLOTS > 3
    v_instance[3] = in_instance_3;
#endif
#elif INSTANCE_SLOTS > 0
    for (int i = 0; i < INSTANCE_SLOTS; ++i) {
        v_instance[i] = INSTANCE.params[i];
    }
#endif
#ifdef PASS_CAPTURE
    // Each vertex on its own pixel of the capture target (the Frame's viewport size).
    vec2 pixel = vec2(gl_VertexID % int(u_frame.y), gl_VertexID / int(u_frame.y)) + 0.5;
    gl_Position = vec4(pixel / u_frame.yz * 2.0 - 1.0, 0.0, 1.0);
#else
    gl_Position = u_view_projection * world;
#endif
}
