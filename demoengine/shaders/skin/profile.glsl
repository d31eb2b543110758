#pragma once
// Skin's diffusion profile as a sum of six Gaussians (d'Eon and Luebke,
// GPU Gems 3 chapter 14, fitted to Donner and Jensen's three-layer skin):
// R(d) = sum_i w_i G(v_i, d), G(v, d) = exp(-d^2 / 2v) / (2 pi v), d in mm.
// The weights of each colour channel sum to 1, so a flat surface keeps its
// energy; what a curved one does with it is pre-integrated (skin/scattering.glsl).
const int PROFILE_GAUSSIANS = 6;
const float PROFILE_VARIANCE[6] = float[6](0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41);  // mm^2
const vec3 PROFILE_WEIGHT[6] = vec3[6](vec3(0.233, 0.455, 0.649), vec3(0.100, 0.336, 0.344),
                                       vec3(0.118, 0.198, 0.000), vec3(0.113, 0.007, 0.007),
                                       vec3(0.358, 0.004, 0.000), vec3(0.078, 0.000, 0.000));
// Where the widest Gaussian has fallen to nothing (6 standard deviations), mm.
const float PROFILE_REACH = 6.0 * 2.7221;
// The curvature (1/mm) the tables reach: a radius of 1 mm.
const float PROFILE_MAX_CURVATURE = 1.0;

vec3 diffusion_profile(float d) {
    vec3 r = vec3(0.0);
    for (int i = 0; i < PROFILE_GAUSSIANS; ++i) {
        float v = PROFILE_VARIANCE[i];
        r += PROFILE_WEIGHT[i] * exp(-d * d / (2.0 * v)) / (6.28318530718 * v);
    }
    return r;
}

// The pre-integrated table's coordinates: n.l across, sqrt(curvature / max) down, texel centres at the ends.
vec2 scattering_table_uv(float n_dot_l, float curvature, vec2 size) {
    vec2 s = vec2(n_dot_l * 0.5 + 0.5, sqrt(clamp(curvature / PROFILE_MAX_CURVATURE, 0.0, 1.0)));
    return (clamp(s, 0.0, 1.0) * (size - 1.0) + 0.5) / size;
}
