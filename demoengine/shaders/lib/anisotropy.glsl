#pragma once
// KHR_materials_anisotropy's GGX, as the glTF Sample Viewer has it: along the
// anisotropy's direction t the roughness alpha_t = mix(alpha, 1, strength^2),
// across it (b) the material's alpha; the image-based light read along the
// reflection of a normal bent towards the direction's perpendicular in the
// view (rougher and more anisotropic: bent further).
#include "lib/brdf.glsl"

float d_ggx_anisotropic(float n_dot_h, float t_dot_h, float b_dot_h, float alpha_t, float alpha_b) {
    float a2 = alpha_t * alpha_b;
    vec3 f = vec3(alpha_b * t_dot_h, alpha_t * b_dot_h, a2 * n_dot_h);
    float w2 = a2 / dot(f, f);
    return a2 * w2 * w2 / PI;
}

// The height-correlated Smith visibility of the anisotropic distribution.
float v_smith_ggx_anisotropic(float n_dot_l, float n_dot_v, float t_dot_v, float b_dot_v, float t_dot_l,
                              float b_dot_l, float alpha_t, float alpha_b) {
    float ggx_v = n_dot_l * length(vec3(alpha_t * t_dot_v, alpha_b * b_dot_v, n_dot_v));
    float ggx_l = n_dot_v * length(vec3(alpha_t * t_dot_l, alpha_b * b_dot_l, n_dot_l));
    return clamp(0.5 / (ggx_v + ggx_l), 0.0, 1.0);
}

// D V of the lobe for light along l seen along v (h their half vector), the anisotropy's direction t
// and its perpendicular b on the surface.
float ggx_anisotropic(vec3 n, vec3 l, vec3 v, vec3 h, vec3 t, vec3 b, float alpha, float strength) {
    float alpha_t = mix(alpha, 1.0, strength * strength);
    float alpha_b = clamp(alpha, 0.001, 1.0);
    float d = d_ggx_anisotropic(clamp(dot(n, h), 0.001, 1.0), dot(t, h), dot(b, h), alpha_t, alpha_b);
    return d * v_smith_ggx_anisotropic(clamp(dot(n, l), 0.0, 1.0), dot(n, v), dot(t, v), dot(b, v), dot(t, l),
                                       dot(b, l), alpha_t, alpha_b);
}

// The normal whose reflection of v the image-based specular is read along.
vec3 anisotropic_bent_normal(vec3 n, vec3 v, vec3 b, float roughness, float strength) {
    vec3 across = cross(b, v);
    vec3 anisotropic_normal = cross(across, b);
    float bend = 1.0 - strength * (1.0 - roughness);
    return normalize(mix(anisotropic_normal, n, bend * bend * bend * bend));
}
