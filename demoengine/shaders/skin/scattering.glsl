#pragma once
// What the diffusion profile does on a curved surface, for a surface shader:
// the pre-integrated table for a light (u_skin_scattering, made once by
// skin/scattering_lut.comp.glsl), and for an environment the same profile on a
// sphere of the surface's curvature as a convolution of the irradiance, which
// scales each spherical-harmonic band l by the profile's Legendre
// coefficient k_l (Funk-Hecke). Per Gaussian of variance v on a sphere of
// radius r, with a = r^2 / v and mu the cosine of the angle to the point:
//   its mass        a I0 = 1 - e^(-2a)
//   a int mu  e^(-a(1-mu)) dmu = 1 - 1/a + (1 + 1/a) e^(-2a)
//   a int mu^2 e^(-a(1-mu)) dmu = 1 - 2/a + 2/a^2 - (1 + 2/a + 2/a^2) e^(-2a)
// and k_l = sum_i w_i a int P_l e^.. / sum_i w_i a I0.
#include "skin/profile.glsl"
uniform sampler2D u_skin_scattering;

// The light a point of curvature (1/mm) receives per unit illuminance, at n.l, per colour channel.
vec3 scattered_cosine(float n_dot_l, float curvature) {
    return texture(u_skin_scattering, scattering_table_uv(n_dot_l, curvature,
                                                          vec2(textureSize(u_skin_scattering, 0)))).rgb;
}

// The profile's band-1 and band-2 coefficients on a sphere of the given curvature (1/mm).
void scattering_bands(float curvature, out vec3 k1, out vec3 k2) {
    float r = 1.0 / clamp(curvature, 1e-5, PROFILE_MAX_CURVATURE);
    vec3 mass = vec3(0.0), first = vec3(0.0), second = vec3(0.0);
    for (int i = 0; i < PROFILE_GAUSSIANS; ++i) {
        float a = r * r / PROFILE_VARIANCE[i];
        float e = exp(-2.0 * a), ia = 1.0 / a;
        float m0 = 1.0 - e;
        float m1 = 1.0 - ia + (1.0 + ia) * e;
        float m2 = 1.0 - 2.0 * ia + 2.0 * ia * ia - (1.0 + 2.0 * ia + 2.0 * ia * ia) * e;
        mass += PROFILE_WEIGHT[i] * m0;
        first += PROFILE_WEIGHT[i] * m1;
        second += PROFILE_WEIGHT[i] * (1.5 * m2 - 0.5 * m0);
    }
    k1 = first / mass;
    k2 = second / mass;
}
