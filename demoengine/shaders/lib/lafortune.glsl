#pragma once
// Lafortune's generalized cosine lobes (Lafortune et al. 1997), isotropic:
// a lobe is rho (Cxy (l_x v_x + l_y v_y) + Cz l_z v_z)^n per channel in the
// surface's frame (N = z), so only N.L, N.V and L.V are needed, no tangent
// frame. lookup/faux_brdf.py's LafortuneModel evaluates the same on the CPU.
#include "lib/brdf.glsl"

vec3 lafortune_lobe(vec3 rho, vec3 cxy, vec3 cz, vec3 exponent, float across, float along) {
    return rho * pow(max(cxy * across + cz * along, vec3(0.0)), exponent);
}

// A diffuse albedo and two lobes, for unit directions l and v about the normal n.
vec3 lafortune_brdf(vec3 diffuse, vec3 rho_1, vec3 cxy_1, vec3 cz_1, vec3 n_1, vec3 rho_2, vec3 cxy_2,
                    vec3 cz_2, vec3 n_2, vec3 n, vec3 l, vec3 v) {
    float along = dot(n, l) * dot(n, v);
    float across = dot(l, v) - along;
    return diffuse / PI + lafortune_lobe(rho_1, cxy_1, cz_1, n_1, across, along)
                        + lafortune_lobe(rho_2, cxy_2, cz_2, n_2, across, along);
}
