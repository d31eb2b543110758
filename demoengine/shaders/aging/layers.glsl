#pragma once
// Time Machine's layered materials: every layer is fully lit, but lighting
// is done once: a pixel's layers are selected or blended first into one set
// of terms (Kd, Ks, b), then each light adds (Ks (N.H)^b + Kd (N.L)) with
// its shadow (the seed's "defer common operations: don't call pow() more
// times than absolutely necessary"). Here Kd is a Lambert albedo (/ pi) and
// the Blinn-Phong lobe is energy-normalized ((b + 8) / (8 pi)), like the
// engine's other Blinn surfaces.
#include "lib/brdf.glsl"
#include "render/frame.glsl"
#include "render/direct_light.glsl"
#include "render/environment.glsl"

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

// The highlight (N.H)^b for exponents 1 to 4096: computed, or read from the
// surface's specular table (lookup/specular.py: (1 - x / b)^b over the
// spread x = b (1 - N.H) and log2 b, the variables it is smooth in; the
// constants are that file's SPREAD and LOG2_SHININESS).
#define SPECULAR_SPREAD 16.0
#define SPECULAR_LOG2_SHININESS 12.0
float highlight(float n_dot_h, float shininess) {
#ifdef HAS_SPECULAR_TABLE
    vec2 cells = vec2(textureSize(u_specular_table, 0));  // samples at the ends' texel centres (lookup/tables.py)
    vec2 at = vec2(shininess * (1.0 - n_dot_h) / SPECULAR_SPREAD, log2(shininess) / SPECULAR_LOG2_SHININESS);
    return texture(u_specular_table, at * (cells - 1.0) / cells + 0.5 / cells).r;
#else
    return pow(n_dot_h, shininess);
#endif
}

// The one lighting of the selected layer, for one light (direct_light.glsl multiplies by N.L).
vec3 layer_brdf(AgingLayer layer, vec3 n, vec3 h) {
    float normalization = (layer.shininess + 8.0) / (8.0 * PI);
    return layer.diffuse / PI + layer.specular * normalization * highlight(max(dot(n, h), 0.0), layer.shininess);
}

// The layer a pixel chose (its surface_prepare sets it): the BRDF every light
// sees, unless the surface lights itself (SURFACE_LIGHT, as the paint does).
AgingLayer g_layer;
#ifndef SURFACE_LIGHT
vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    return layer_brdf(g_layer, n, h);
}
#endif

// The layers' one lighting: the ambient light on ``albedo`` (dimmed by the
// vertices' baked occlusion) and every light through the surface's BRDF, at
// the world normal ``n`` (shade_layers_at), or at the geometric normal bent
// by ``bent`` (tangent space, along ``uv``'s frame: shade_layers).
vec3 shade_layers_at(vec3 albedo, vec3 n, vec3 n_geometric) {
    vec3 v = towards_viewer(v_world);
    vec3 ambient = albedo * ambient_diffuse(ambient_normal(n, n_geometric));
    return ambient * v_occlusion + direct_light(v_world, n, n_geometric, v);
}

vec3 shade_layers(vec3 albedo, vec3 bent, vec2 uv) {
    vec3 n_geometric = geometric_normal();
    return shade_layers_at(albedo, perturb_normal(n_geometric, bent, uv, 1.0), n_geometric);
}
