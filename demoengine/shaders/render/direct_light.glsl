#pragma once
// The loop over the frame's lights that every lit surface shares. The
// surface defines surface_brdf (reading whatever per-pixel values it set
// up, such as its albedo) before calling direct_light: shading inputs are
// chosen first, then lit once (Time Machine's "deferred" layering). A
// surface whose light reaches past the terminator (scattering skin) defines
// SURFACE_LIGHT and surface_light instead, which includes the cosine and is
// called for every light, facing or not.
#include "render/lights.glsl"

#ifdef SURFACE_LIGHT
// Reflected radiance per unit illuminance for light arriving along l, seen along v, cosine included.
vec3 surface_light(vec3 n, vec3 l, vec3 v);
#else
// Reflected radiance per unit illuminance for light arriving along l
// (towards the light), seen along v, with half vector h and shading normal n.
vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h);
#endif

// Light reflected towards v from every light, shadows included.
// n_geometric (the unperturbed normal) offsets the shadow lookups.
vec3 direct_light(vec3 p, vec3 n, vec3 n_geometric, vec3 v) {
    vec3 color = vec3(0.0);
#if LIGHT_COUNT > 0
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        vec3 l;
        vec3 illuminance = light_illuminance(i, p, l);
#ifndef SURFACE_LIGHT
        float n_dot_l = dot(n, l);
        if (n_dot_l <= 0.0) {
            continue;
        }
#endif
        float shadow = 1.0;
#if SHADOW_COUNT > 0
        if (i < SHADOW_COUNT) {
            shadow = light_shadow(i, p, n_geometric);
        }
#endif
#ifdef SURFACE_LIGHT
        color += surface_light(n, l, v) * illuminance * shadow;
#else
        color += surface_brdf(n, l, v, normalize(l + v)) * illuminance * n_dot_l * shadow;
#endif
    }
#endif
    return color;
}
