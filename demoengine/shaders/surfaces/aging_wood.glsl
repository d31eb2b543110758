#pragma once
// Time Machine's wood: the bed's planks fade with the years and crack.
// Fading is continuous: a velocity map (fade_map's red, per year, scaled by
// fade_rate) grows the faded layer in (aging/reveal.glsl's grown). Cracks
// are revealed: crack_map's red is each texel's reveal time (over
// AGE_SPAN years), its green the crack's depth profile; once age passes a
// texel's reveal time it turns to the crack layer (darkened, no
// highlight) and the revealed cracks' depth bends the normal by its slope
// from the four neighbours (a dynamic bump whose growth is the reveal).
// The layers are chosen first and lit once (aging/layers.glsl).
#include "aging/reveal.glsl"
#include "aging/layers.glsl"

vec3 g_bent;  // the tangent-space normal the cracks make (0, 0, 1 where none)

float surface_prepare() {
    vec3 grain = vec3(1.0);
#ifdef HAS_GRAIN_MAP
    grain = texture(u_grain_map, slot_uv(GRAIN_MAP_UV, u_grain_map_transform)).rgb;
#endif
    AgingLayer fresh = AgingLayer(u_color * grain * v_color.rgb, u_specular, u_shininess);
    AgingLayer faded = AgingLayer(u_faded_color * mix(vec3(dot(grain, vec3(0.2126, 0.7152, 0.0722))), grain, 0.3),
                                  u_specular * 0.2, max(1.0, u_shininess * 0.25));
    float velocity = 1.0;
#ifdef HAS_FADE_MAP
    velocity = texture(u_fade_map, slot_uv(FADE_MAP_UV, u_fade_map_transform)).r;
#endif
    g_layer = blend_layers(fresh, faded, grown(u_age, u_fade_rate * velocity));
    g_bent = vec3(0.0, 0.0, 1.0);
#ifdef HAS_CRACK_MAP
    vec2 uv = slot_uv(CRACK_MAP_UV, u_crack_map_transform);
    float cracked = revealed_profile(u_crack_map, uv, u_age);
    if (cracked > 0.0) {
        g_layer = AgingLayer(g_layer.diffuse * (1.0 - u_crack_darkening * cracked), vec3(0.0), 1.0);
    }
    g_bent = normalize(vec3(revealed_slope(u_crack_map, uv, u_age) * u_crack_bump, 1.0));  // a crack is a dip
#endif
    return 1.0;
}

vec3 surface_shade() {
#ifdef HAS_CRACK_MAP
    return shade_layers(g_layer.diffuse, g_bent, slot_uv(CRACK_MAP_UV, u_crack_map_transform));
#else
    return shade_layers(g_layer.diffuse, g_bent, v_texcoord_0);
#endif
}
