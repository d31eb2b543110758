#pragma once
#include "noise.glsl"
#include "poisson.glsl"
// Percentage-closer filtering of a depth map with compare sampling: each tap
// returns the fraction of a 2x2 footprint that is lit, and the taps form a
// Poisson disc rotated by a per-pixel angle, so that a few taps give a smooth
// penumbra instead of banding. Up to 16 taps.

// light_ndc: the point in the light's clip space after the divide, in [-1, 1].
// radius: the filter radius in shadow-map texels; samples: taps, 1 to 16.
// Returns 1 lit, 0 shadowed.
float shadow_pcf(sampler2DShadow shadow_map, vec3 light_ndc, float radius, vec2 pixel, int samples) {
    vec3 p = light_ndc * 0.5 + 0.5;
    if (p.z >= 1.0) {
        return 1.0;  // beyond the light's far plane: nothing can shadow it
    }
    vec2 texel = 1.0 / vec2(textureSize(shadow_map, 0));
    float angle = 6.28318530718 * interleaved_gradient_noise(pixel);
    mat2 spin = mat2(cos(angle), sin(angle), -sin(angle), cos(angle));
    float lit = 0.0;
    int taps = clamp(samples, 1, 16);
    for (int i = 0; i < 16; ++i) {
        if (i >= taps) {
            break;
        }
        vec2 offset = spin * POISSON_DISC[i] * radius * texel;
        lit += texture(shadow_map, vec3(p.xy + offset, p.z));
    }
    return lit / float(taps);
}
