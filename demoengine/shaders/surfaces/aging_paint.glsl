#pragma once
// Time Machine's paint: a colour-shifting lacquer (the faux BRDF,
// lookup/faux_brdf.py: a (N.L, N.H) table of the reflected colour with the
// highlight's intensity factored out, floor + (1 - floor) (N.H)^s computed
// here; without the table, the Lafortune model it came from, computed),
// bleaching by oxidation (a velocity map grows the bleached colour
// in), bubbling (a dynamic bump: bubble heights x growth x age, normals from
// the neighbours at the pixel's mip level, four fetches or one of the
// surround map when its slot is filled), and rust revealed where the age
// passes a texel's light-rust time, deepening towards the deep-rust colour
// by the rust interpolation (computed, or read from its baked table when
// the rust_table slot is filled), broken up by a fine grain where the
// rust_grain_map slot is filled (ragged edges, deep flecks, its albedo's
// speckle and its pitted normal). Paint or rust is chosen first, then lit
// once per light; the lacquer's term carries its own cosine (SURFACE_LIGHT).
#define SURFACE_LIGHT
#include "aging/reveal.glsl"
#include "aging/layers.glsl"
#include "aging/rust.glsl"
#include "aging/dynamic_bump.glsl"
#include "lib/lafortune.glsl"

vec3 g_paint;      // the paint's tint
float g_bleached;  // how far oxidation has bleached it
float g_rusted;    // 1 where rust has come
AgingLayer g_rust;
vec3 g_bubbled;    // the bubbles' tangent-space normal
float g_grain_height;  // the rust grain's height (0..1 of u_rust_grain_bump)

// The bubbles' texture coordinates (their tangent frame's): the surround map's where it is read.
vec2 bubble_uv() {
#if defined(HAS_BUBBLE_SURROUND)
    return slot_uv(BUBBLE_SURROUND_UV, u_bubble_surround_transform);
#elif defined(HAS_BUBBLE_MAP)
    return slot_uv(BUBBLE_MAP_UV, u_bubble_map_transform);
#else
    return v_texcoord_0;
#endif
}

// The lacquer's reflected light for a unit light, cosine included.
vec3 lacquer(vec3 n, vec3 l, vec3 v, float n_dot_l, float n_dot_h) {
#ifdef HAS_PAINT_BRDF_MAP
    vec2 cells = vec2(textureSize(u_paint_brdf_map, 0));  // samples at the ends' texel centres (lookup/tables.py)
    vec3 colour = texture(u_paint_brdf_map, vec2(n_dot_l, n_dot_h) * (cells - 1.0) / cells + 0.5 / cells).rgb;
    return colour * u_brdf_range * (u_brdf_floor + (1.0 - u_brdf_floor) * pow(n_dot_h, u_brdf_shininess));
#else
    return lafortune_brdf(u_brdf_diffuse, u_lobe_1_rho, u_lobe_1_cxy, u_lobe_1_cz, u_lobe_1_exponent, u_lobe_2_rho,
                          u_lobe_2_cxy, u_lobe_2_cz, u_lobe_2_exponent, n, l, v) * n_dot_l;
#endif
}

vec3 surface_light(vec3 n, vec3 l, vec3 v) {
    vec3 h = normalize(l + v);
    float n_dot_l = max(dot(n, l), 0.0);
    float n_dot_h = max(dot(n, h), 0.0);
    vec3 paint = mix(lacquer(n, l, v, n_dot_l, n_dot_h) * g_paint, u_bleach_color / PI * n_dot_l, g_bleached);
    return mix(paint, layer_brdf(g_rust, n, h) * n_dot_l, g_rusted);
}

float surface_prepare() {
    g_paint = u_paint_color * v_color.rgb;
#ifdef HAS_PAINT_COLOR_MAP
    g_paint *= texture(u_paint_color_map, slot_uv(PAINT_COLOR_MAP_UV, u_paint_color_map_transform)).rgb;
#endif
    float velocity = 1.0;
#ifdef HAS_OXIDATION_MAP
    velocity = texture(u_oxidation_map, slot_uv(OXIDATION_MAP_UV, u_oxidation_map_transform)).r;
#endif
    g_bleached = grown(u_age, u_bleach_rate * velocity);
    g_rusted = 0.0;
    float depth = 0.0;
    vec4 grain = vec4(0.5);  // the rust's grain: none
#ifdef HAS_RUST_GRAIN_MAP
    grain = texture(u_rust_grain_map, slot_uv(RUST_GRAIN_MAP_UV, u_rust_grain_map_transform));
#endif
    float shift = grain.g - 0.5;
#ifdef HAS_RUST_MAP
    vec2 reveal = texture(u_rust_map, slot_uv(RUST_MAP_UV, u_rust_map_transform)).rg * AGE_SPAN;
    g_rusted = revealed(u_age, reveal.x - shift * u_rust_grain_edge);
#ifdef HAS_RUST_TABLE
    depth = rust_depth_table(u_rust_table, u_rust_coordinates, u_rust_range, u_age, reveal.x, reveal.y);
#else
    depth = rust_depth(u_age, reveal.x, reveal.y);
#endif
#endif
    depth = clamp(depth + shift * u_rust_grain_depth, 0.0, 1.0);
    g_rust = AgingLayer(mix(u_light_rust_color, u_deep_rust_color, depth) * (2.0 * grain.r), u_rust_specular,
                        u_rust_shininess);
    g_bubbled = vec3(0.0, 0.0, 1.0);
#if defined(HAS_BUBBLE_SURROUND)
    float lod = textureQueryLod(u_bubble_surround, bubble_uv()).x;
    g_bubbled = bump_normal(surround_bump_slope(u_bubble_surround, bubble_uv(), lod, u_age, u_bubble_scale));
#elif defined(HAS_BUBBLE_MAP)
    float lod = textureQueryLod(u_bubble_map, bubble_uv()).x;
    g_bubbled = bump_normal(dynamic_bump_slope(u_bubble_map, bubble_uv(), lod, u_age, u_bubble_scale));
#endif
    g_grain_height = grain.b;
    return 1.0;
}

vec3 surface_shade() {
    vec3 albedo = mix(mix(g_paint * u_lacquer_albedo, u_bleach_color, g_bleached), g_rust.diffuse, g_rusted);
    vec3 n_geometric = geometric_normal();
    vec3 n = perturb_normal(n_geometric, g_bubbled, bubble_uv(), 1.0);
#ifdef HAS_RUST_GRAIN_MAP
    vec3 pitted = height_bumped_normal(n_geometric, g_grain_height * u_rust_grain_bump);  // every pixel: derivatives
    n = g_rusted > 0.5 ? pitted : n;  // rust's own relief where it has come (the bubbles burst with the paint)
#endif
    return shade_layers_at(albedo, n, n_geometric);
}
