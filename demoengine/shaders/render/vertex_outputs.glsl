#pragma once
// What the last stage before the fragment stage hands it (render/varyings.glsl
// is the fragment stage's side): the mesh vertex stage's, or a tessellated
// patch table's evaluation stage's (subdivision/evaluation.glsl).
out vec3 v_world;
// Only what the mesh has is passed on (surface.glsl stands in constants for
// the rest), so a plain mesh costs no more interpolation than a bare shader.
#ifdef HAS_NORMAL
out vec3 v_normal;
#endif
#ifdef HAS_TANGENT
out vec4 v_tangent;
#endif
#ifdef HAS_TEXCOORD_0
out vec2 v_texcoord_0;
#endif
#ifdef HAS_TEXCOORD_1
out vec2 v_texcoord_1;
#endif
#ifdef HAS_COLOR_0
out vec4 v_color;
#endif
#ifdef HAS_OCCLUSION
out float v_occlusion;
#endif
#ifdef HAS_RIBBON
out float v_ribbon_coverage;
#endif
#ifdef HAS_CURVATURE
out float v_curvature;
#endif
#ifdef HAS_BENT_NORMAL
out vec3 v_bent_normal;
#endif
#ifdef HAS_TRANSMISSION
flat out vec3 v_model_scale;
#endif
#if INSTANCE_SLOTS > 0
flat out vec4 v_instance[INSTANCE_SLOTS];
#endif
