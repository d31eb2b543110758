#pragma once
// Time Machine's layered materials: every layer is fully lit, but lighting
// is done once: a pixel's layers are selected or blended first into one set
// of terms (Kd, Ks, b), then each light adds (Ks (N.H)^b + Kd (N.L)) with
// its shadow (the seed's "defer common operations: don't call pow() more
// times than absolutely necessary"). Here Kd is a Lambert albedo (/ pi) and
// the Blinn-Phong lobe is energy-normalized ((b + 8) / (8 pi)), like the
// engine's other Blinn surfaces.
#include "lib/brdf.glsl"

struct AgingLayer {
    vec3 diffuse;    // Kd: albedo
    vec3 specular;   // Ks
    float shininess; // b
};

// Two layers blended by t (0: a, 1: b); the exponent geometrically, so a dull layer fades in evenly.
AgingLayer blend_layers(AgingLayer a, AgingLayer b, float t) {
    return AgingLayer(mix(a.diffuse, b.diffuse, t), mix(a.specular, b.specular, t),
                      exp2(mix(log2(a.shininess), log2(b.shininess), t)));
}

// The one lighting of the selected layer, for one light (direct_light.glsl multiplies by N.L).
vec3 layer_brdf(AgingLayer layer, vec3 n, vec3 h) {
    float normalization = (layer.shininess + 8.0) / (8.0 * PI);
    return layer.diffuse / PI + layer.specular * normalization * pow(max(dot(n, h), 0.0), layer.shininess);
}
