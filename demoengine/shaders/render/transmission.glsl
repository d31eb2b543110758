#pragma once
// Light through a surface from what is drawn behind it (KHR_materials_transmission,
// KHR_materials_volume), as the glTF Sample Viewer draws it: the renderer draws
// transmitting surfaces in a pass of their own, over a mipmapped copy of the
// frame drawn before them (u_transmission_source: the pass's viewport, pre-exposed). The view ray,
// refracted into the surface by its index of refraction, leaves a volume of
// thickness d (the mesh's units, scaled by the node's) d further on; the frame
// is looked up where that point projects, blurred by a mip level that grows
// with the roughness the refraction spreads (none at ior 1), and what the
// volume absorbs on the way taken off by Beer-Lambert's law. A thin wall
// (thickness 0) looks straight through. Surfaces behind another transmitting
// one are not in the copy (the Sample Viewer's limit too). Dispersion
// (HAS_DISPERSION) refracts each colour by its own index.
#include "render/frame.glsl"
#include "lib/brdf.glsl"

uniform sampler2D u_transmission_source;

// How much of a surface's roughness spreads the light through it: none at ior 1, all from 1.5.
float refraction_spread(float ior) {
    return clamp(ior * 2.0 - 2.0, 0.0, 1.0);
}

// From the surface, where the view ray refracted by ior leaves a volume of thickness (model units).
vec3 transmission_ray(vec3 n, vec3 v, float thickness, float ior) {
    return normalize(refract(-v, n, 1.0 / ior)) * thickness * v_model_scale;
}

// What is left of light after travelling distance through the volume: attenuation_color at
// attenuation_distance (infinite: nothing absorbed).
vec3 volume_transmittance(float distance, vec3 attenuation_color, float attenuation_distance) {
    if (isinf(attenuation_distance)) {
        return vec3(1.0);
    }
    return exp(log(max(attenuation_color, vec3(1e-8))) * (distance / attenuation_distance));
}

// One mip level of the copy through a cubic B-spline (four bilinear taps, weighted and placed so
// their sum is the sixteen-texel filter): a blurred level magnified bilinearly shows its texels as
// blocks, which frosted glass would show. As three.js samples its transmission.
vec3 bicubic_level(vec2 uv, int level) {
    vec2 size = vec2(textureSize(u_transmission_source, level));
    vec2 texel = uv * size + 0.5;
    vec2 f = fract(texel);
    vec2 w0 = (1.0 / 6.0) * (f * (f * (3.0 - f) - 3.0) + 1.0);
    vec2 w1 = (1.0 / 6.0) * (f * f * (3.0 * f - 6.0) + 4.0);
    vec2 w2 = (1.0 / 6.0) * (f * (f * (3.0 - 3.0 * f) + 3.0) + 1.0);
    vec2 w3 = (1.0 / 6.0) * (f * f * f);
    vec2 g0 = w0 + w1, g1 = w2 + w3;
    vec2 low = (floor(texel) - 1.0 + w1 / g0 - 0.5) / size;   // the taps between texels -1, 0 and 1, 2
    vec2 high = (floor(texel) + 1.0 + w3 / g1 - 0.5) / size;
    float lod = float(level);
    return g0.y * (g0.x * textureLod(u_transmission_source, low, lod).rgb
                   + g1.x * textureLod(u_transmission_source, vec2(high.x, low.y), lod).rgb)
         + g1.y * (g0.x * textureLod(u_transmission_source, vec2(low.x, high.y), lod).rgb
                   + g1.x * textureLod(u_transmission_source, high, lod).rgb);
}

// The radiance drawn behind the surface where world point exit projects, blurred for a surface of
// perceptual roughness.
vec3 frame_behind(vec3 exit_point, float roughness, float ior) {
    vec4 exit = u_view_projection * vec4(exit_point, 1.0);  // the copy is the pass's viewport
    vec2 uv = exit.xy / exit.w * 0.5 + 0.5;
    ivec2 size = textureSize(u_transmission_source, 0);
    float lod = log2(float(size.x)) * roughness * refraction_spread(ior);
    int last = int(log2(float(max(size.x, size.y))));  // the mip chain's smallest level
    int level = min(int(lod), last);  // between two levels, each filtered
    vec3 radiance = mix(bicubic_level(uv, level), bicubic_level(uv, min(level + 1, last)), fract(lod));
    return radiance / max(u_camera.w, 1e-30);
}

// The light of a punctual light arriving along l (towards it) through the surface, per unit
// illuminance: the GGX lobe about l mirrored through the surface, weighted by what its Fresnel lets in.
vec3 transmitted_brdf(vec3 n, vec3 l, vec3 v, float alpha, vec3 f0, vec3 f90, float ior) {
    float spread = max(alpha * refraction_spread(ior), 1e-3);
    vec3 l_mirror = normalize(l - 2.0 * n * dot(l, n));
    vec3 h = normalize(l_mirror + v);
    vec3 fresnel = f_schlick(f0, f90, clamp(dot(v, h), 0.0, 1.0));
    return (1.0 - fresnel) * d_ggx(clamp(dot(n, h), 0.0, 1.0), spread)
         * v_smith_ggx_correlated(max(dot(n, v), 1e-4), clamp(dot(n, l_mirror), 0.0, 1.0), spread);
}

// The light drawn behind the surface that reaches the viewer at p through it: the frame where the
// view ray, refracted by ior through thickness (model units), leaves the volume, blurred for its
// roughness; with dispersion (KHR_materials_dispersion, 20 / the Abbe number) each colour refracted
// by its own ior, spread about ior by (ior - 1) dispersion / 20 in all.
vec3 refracted_radiance(vec3 p, vec3 n, vec3 v, float thickness, float roughness, float ior, float dispersion) {
#ifdef HAS_DISPERSION
    float half_spread = (ior - 1.0) * 0.025 * dispersion;
    vec3 iors = vec3(ior - half_spread, ior, ior + half_spread);
    vec3 radiance;
    for (int i = 0; i < 3; ++i) {
        radiance[i] = frame_behind(p + transmission_ray(n, v, thickness, iors[i]), roughness, iors[i])[i];
    }
    return radiance;
#else
    return frame_behind(p + transmission_ray(n, v, thickness, ior), roughness, ior);
#endif
}
