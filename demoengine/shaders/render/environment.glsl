#pragma once
// Image-based lighting from the frame's environment (render/environment.py):
// the irradiance cube (the diffuse light), the diffuse polynomial of its
// nine SH coefficients (in the Lights block; for light whose bands are
// scaled apart), the prefiltered specular cube, the split-sum BRDF table,
// and the cubes the seed's skin shader indexes (hilight by eye direction,
// normalization by any vector). Every lookup turns a world direction into
// the environment's frame first.
#include "render/frame.glsl"
#include "lib/brdf.glsl"

// The split-sum table (render/environment.py's brdf_lut, a lookup table every program that declares it
// gets): its texels hold n.v and roughness from 0 to 1 inclusive.
uniform sampler2D u_env_brdf;

// The split-sum scale and bias on f0, (A, B); A + B is the GGX lobe's directional albedo.
vec2 split_sum(float n_dot_v, float roughness) {
    float size = float(textureSize(u_env_brdf, 0).x);
    return texture(u_env_brdf, (vec2(n_dot_v, roughness) * (size - 1.0) + 0.5) / size).rg;
}
#ifdef HAS_ENVIRONMENT
#include "render/lights.glsl"
uniform samplerCube u_env_specular;
uniform samplerCube u_env_irradiance;
uniform samplerCube u_env_hilight;
uniform samplerCube u_env_normalization;

// World direction to the environment's (it is turned by the rotation about +Y).
vec3 environment_direction(vec3 d) {
    float c = u_env_params.z, s = u_env_params.w;
    return vec3(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
}

// The radiance a white Lambertian surface of normal n reflects (irradiance / pi), from the SH,
// with bands 1 and 2 scaled by k1 and k2 (a convolution by a zonal kernel, such as skin's scattering).
vec3 environment_diffuse_bands(vec3 n, vec3 k1, vec3 k2) {
    vec3 d = environment_direction(n);
    vec3 band1 = u_env_sh[1].rgb * d.y + u_env_sh[2].rgb * d.z + u_env_sh[3].rgb * d.x;
    vec3 band2 = u_env_sh[4].rgb * (d.x * d.y) + u_env_sh[5].rgb * (d.y * d.z)
               + u_env_sh[6].rgb * (3.0 * d.z * d.z - 1.0) + u_env_sh[7].rgb * (d.x * d.z)
               + u_env_sh[8].rgb * (d.x * d.x - d.y * d.y);
    return max(u_env_sh[0].rgb + k1 * band1 + k2 * band2, vec3(0.0));
}

// The radiance a white Lambertian surface of normal n reflects: the irradiance cube, the source
// convolved with the cosine (nine SH coefficients ring on a bright sky; they serve the bands above).
vec3 environment_diffuse(vec3 n) {
    return texture(u_env_irradiance, environment_direction(n)).rgb * u_env_params.x;
}

// The environment prefiltered by GGX at perceptual roughness, along r.
vec3 environment_specular(vec3 r, float roughness) {
    return textureLod(u_env_specular, environment_direction(r), roughness * u_env_params.y).rgb * u_env_params.x;
}


// The seed's pass-through light, by eye direction.
vec3 environment_hilight(vec3 eye_direction) {
    return texture(u_env_hilight, environment_direction(eye_direction)).rgb * u_env_params.x;
}

// The seed's normalization cube: any vector to unit length by one lookup.
vec3 normalize_by_cube(vec3 v) {
    return texture(u_env_normalization, v).rgb * 2.0 - 1.0;
}
#endif

// What a surface receives from its surroundings: the environment where the
// view has one, else the ambient hemisphere (render/frame.glsl) with the
// analytic split-sum fit (lib/brdf.glsl).
vec3 ambient_diffuse(vec3 n) {
#ifdef HAS_ENVIRONMENT
    return environment_diffuse(n);
#else
    return ambient_radiance(n);
#endif
}

// The ambient diffuse light with its bands scaled (the hemisphere is bands 0 and 1: sky and ground).
vec3 ambient_diffuse_bands(vec3 n, vec3 k1, vec3 k2) {
#ifdef HAS_ENVIRONMENT
    return environment_diffuse_bands(n, k1, k2);
#else
    return 0.5 * (u_sky_color.rgb + u_ground_color.rgb) + k1 * (0.5 * n.y) * (u_sky_color.rgb - u_ground_color.rgb);
#endif
}

vec3 ambient_specular(vec3 r, float roughness) {
#ifdef HAS_ENVIRONMENT
    return environment_specular(r, roughness);
#else
    return ambient_radiance(r);
#endif
}

