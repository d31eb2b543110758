#pragma once
// KHR_materials_iridescence: the Fresnel of a thin film over the material
// (soap bubbles, oil on water, beetles), Belcour and Barla's model ("A
// Practical Extension to Microfacet Theory for the Modeling of Varying
// Iridescence", 2017) as the glTF Sample Viewer evaluates it: the film's
// two interfaces (air to the film's ior, the film to the base's ior from its
// F0), the optical path difference of its thickness, and the interference
// of the first orders integrated against the eye's colour matching
// functions in Fourier space, to linear Rec. 709.
#include "lib/brdf.glsl"

const mat3 XYZ_TO_REC709 = mat3(3.2404542, -0.9692660, 0.0556434,
                                -1.5371385, 1.8760108, -0.2040259,
                                -0.4985314, 0.0415560, 1.0572252);

// The colour matching functions' response to an optical path difference (nm) with a phase shift.
vec3 film_sensitivity(float path_difference, vec3 shift) {
    float phase = 2.0 * PI * path_difference * 1.0e-9;
    vec3 value = vec3(5.4856e-13, 4.4201e-13, 5.2481e-13);
    vec3 position = vec3(1.6810e+06, 1.7953e+06, 2.2084e+06);
    vec3 variance = vec3(4.3278e+09, 9.3046e+09, 6.6121e+09);
    vec3 xyz = value * sqrt(2.0 * PI * variance) * cos(position * phase + shift) * exp(-phase * phase * variance);
    xyz.x += 9.7470e-14 * sqrt(2.0 * PI * 4.5282e+09) * cos(2.2399e+06 * phase + shift[0])
           * exp(-4.5282e+09 * phase * phase);
    return XYZ_TO_REC709 * (xyz / 1.0685e-7);
}

vec3 ior_to_f0(vec3 transmitted, float incident) {
    vec3 r = (transmitted - incident) / (transmitted + incident);
    return r * r;
}

// The Fresnel of a film of ior film_ior and thickness (nm) in air over a base of F0 base_f0, seen
// at cos_view; a film thinner than 30 nm fades into air (no film, the base's Fresnel).
vec3 film_fresnel(float film_ior, float cos_view, float thickness, vec3 base_f0) {
    float ior = mix(1.0, film_ior, smoothstep(0.0, 0.03, thickness));
    float sin_inside_squared = (1.0 - cos_view * cos_view) / (ior * ior);
    float cos_inside_squared = 1.0 - sin_inside_squared;
    if (cos_inside_squared < 0.0) {
        return vec3(1.0);  // total internal reflection
    }
    float cos_inside = sqrt(cos_inside_squared);
    float r12 = f_schlick(ior_to_f0(vec3(ior), 1.0), vec3(1.0), cos_view).x;  // air to film
    float t121 = 1.0 - r12;
    float phi21 = ior < 1.0 ? 0.0 : PI;
    vec3 root = sqrt(clamp(base_f0, 0.0, 0.9999));
    vec3 base_ior = (1.0 + root) / (1.0 - root);
    vec3 r23 = f_schlick(ior_to_f0(base_ior, ior), vec3(1.0), cos_inside);  // film to base
    vec3 phi23 = mix(vec3(0.0), vec3(PI), lessThan(base_ior, vec3(ior)));
    float path_difference = 2.0 * ior * thickness * cos_inside;
    vec3 phi = vec3(phi21) + phi23;
    vec3 r123 = clamp(r12 * r23, 1e-5, 0.9999);
    vec3 rs = t121 * t121 * r23 / (1.0 - r123);
    vec3 reflected = r12 + rs;  // the m = 0 term
    vec3 cm = rs - t121;
    for (int m = 1; m <= 2; ++m) {
        cm *= sqrt(r123);
        reflected += cm * 2.0 * film_sensitivity(float(m) * path_difference, float(m) * phi);
    }
    return max(reflected, vec3(0.0));  // out-of-gamut colours clamped
}
