#pragma once
// What the mesh vertex stage hands the fragment stage of every pass.
in vec3 v_world;
#ifdef HAS_NORMAL
in vec3 v_normal;
#endif
#ifdef HAS_TANGENT
in vec4 v_tangent;
#endif
#ifdef HAS_TEXCOORD_0
in vec2 v_texcoord_0;
#else
const vec2 v_texcoord_0 = vec2(0.0);
#endif
#ifdef HAS_TEXCOORD_1
in vec2 v_texcoord_1;
#else
const vec2 v_texcoord_1 = vec2(0.0);
#endif
#ifdef HAS_COLOR_0
in vec4 v_color;
#else
const vec4 v_color = vec4(1.0);  // glTF: no COLOR_0 is white
#endif
#ifdef HAS_OCCLUSION
in float v_occlusion;   // _OCCLUSION: ambient occlusion baked per vertex (1: open)
#else
const float v_occlusion = 1.0;
#endif
#ifdef HAS_CURVATURE
in float v_curvature;   // _CURVATURE: the surface's curvature, 1 / world units
#endif
#ifdef HAS_RIBBON
in float v_ribbon_coverage;  // the strand's share of its ribbon's drawn width (thin strands are widened)
#else
const float v_ribbon_coverage = 1.0;
#endif
#ifdef HAS_BENT_NORMAL
in vec3 v_bent_normal;
#endif
#ifdef HAS_TRANSMISSION
flat in vec3 v_model_scale;  // the lengths of the model matrix's axes: a volume's thickness to world units
#endif
