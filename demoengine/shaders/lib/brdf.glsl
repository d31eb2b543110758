#pragma once
// The specular and diffuse lobes of glTF's metallic-roughness model, as
// Filament writes them: GGX distribution, height-correlated Smith
// visibility, Schlick's Fresnel, Lambert diffuse.
const float PI = 3.14159265358979;

float d_ggx(float n_dot_h, float alpha) {
    float a2 = alpha * alpha;
    float f = (n_dot_h * a2 - n_dot_h) * n_dot_h + 1.0;
    return a2 / (PI * f * f);
}

float v_smith_ggx_correlated(float n_dot_v, float n_dot_l, float alpha) {
    float a2 = alpha * alpha;
    float ggx_l = n_dot_v * sqrt((-n_dot_l * a2 + n_dot_l) * n_dot_l + a2);
    float ggx_v = n_dot_l * sqrt((-n_dot_v * a2 + n_dot_v) * n_dot_v + a2);
    return 0.5 / max(ggx_v + ggx_l, 1e-6);
}

vec3 f_schlick(vec3 f0, float v_dot_h) {
    return f0 + (vec3(1.0) - f0) * pow(1.0 - v_dot_h, 5.0);
}

// Schlick's Fresnel towards f90 at grazing (KHR_materials_specular's weight on a dielectric).
vec3 f_schlick(vec3 f0, vec3 f90, float v_dot_h) {
    return f0 + (f90 - f0) * pow(1.0 - v_dot_h, 5.0);
}
