#pragma once
// The frame's punctual lights (KHR_lights_punctual units) and shadow maps,
// their block declared in render/uniforms.py (with its limits MAX_LIGHTS and
// MAX_SHADOWS). LIGHT_COUNT, LIGHT_KINDS (each light's kind: 0
// directional, 1 point, 2 spot) and SHADOW_COUNT are the program variant's, so each light's code is only its kind's (a software
// rasterizer runs both sides of a branch) and with no shadows the
// filtering code is not compiled at all. Lights that cast shadows come
// first: light i has shadow map i when i < SHADOW_COUNT. MASK_COUNT spot
// lights carry a projected mask (their mask.w its slot in u_light_masks).
#include "lib/shadow.glsl"
#include "generated/lights_block.glsl"

#ifndef LIGHT_COUNT
#define LIGHT_COUNT 0
#endif
#ifndef SHADOW_COUNT
#define SHADOW_COUNT 0
#endif
#ifndef MASK_COUNT
#define MASK_COUNT 0
#endif
#if LIGHT_COUNT > 0
const int LIGHT_KIND[LIGHT_COUNT] = int[LIGHT_COUNT](LIGHT_KINDS);
#endif

#if SHADOW_COUNT > 0
uniform sampler2DShadow u_shadow_maps[SHADOW_COUNT];
#endif
#if MASK_COUNT > 0
uniform sampler2D u_light_masks[MASK_COUNT];

// A spot light's mask where the ray from it along ``outward`` lands: the image as
// the light sees it down its axis, its top towards the light's up, its edges at the outer cone.
vec3 light_mask(Light light, vec3 outward) {
    vec3 axis = light.direction.xyz, right = light.mask.xyz;
    vec3 up = cross(-axis, right);
    float along = max(dot(outward, axis), 1e-6) * light.spot.z;
    vec2 uv = vec2(0.5 + 0.5 * dot(outward, right) / along, 0.5 - 0.5 * dot(outward, up) / along);
    return textureLod(u_light_masks[int(light.mask.w)], uv, 0.0).rgb;  // level 0: the loop's branches leave no derivatives
}
#endif

#if LIGHT_COUNT > 0
// Illuminance (lux, times colour) at p from light i arriving perpendicular
// to direction l (towards the light).
vec3 light_illuminance(int i, vec3 p, out vec3 l) {
    Light light = u_lights[i];
    int kind = LIGHT_KIND[i];
    if (kind == 0) {
        l = -light.direction.xyz;
        return light.color.rgb;
    }
    vec3 to_light = light.position_range.xyz - p;
    float d2 = max(dot(to_light, to_light), 1e-8);
    l = to_light * inversesqrt(d2);
    float attenuation = 1.0 / d2;
    float range = light.position_range.w;
    if (range > 0.0) {
        float ratio = d2 / (range * range);
        attenuation *= clamp(1.0 - ratio * ratio, 0.0, 1.0);
    }
    vec3 color = light.color.rgb;
    if (kind == 2) {
        float cd = dot(light.direction.xyz, -l);
        float spot = clamp(cd * light.spot.x + light.spot.y, 0.0, 1.0);
        attenuation *= spot * spot;
#if MASK_COUNT > 0
        if (light.mask.w >= 0.0) {
            color *= light_mask(light, -l);
        }
#endif
    }
    return color * attenuation;
}
#endif

#if SHADOW_COUNT > 0
// 1 where shadowed light i (< SHADOW_COUNT) reaches p, 0 in its shadow,
// between in the penumbra; n offsets the lookup against acne.
float light_shadow(int i, vec3 p, vec3 n) {
    vec4 params = u_shadow_params[i];
    float offset = params.z;
    if (LIGHT_KIND[i] == 2) {
        offset *= length(u_lights[i].position_range.xyz - p);  // a spot's texel grows with distance
    }
    vec4 clip = u_shadow_matrices[i] * vec4(p + n * offset, 1.0);
    return shadow_pcf(u_shadow_maps[i], clip.xyz / clip.w, params.y, gl_FragCoord.xy, int(params.x));
}
#endif
