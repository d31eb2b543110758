#pragma once
// Time Machine's chrome: a shiny layer reflecting two environments, the
// "new" one and the "old" (blurred) one, blended by age; dust and small
// damage fade the reflection (a velocity map grows dust in); rust is
// revealed where the age passes a texel's rust time, as a rust layer with
// the bumps and scratches its height profile makes, which also bend the
// reflection vector (bumpy reflection, EMBM-style). The layer (chrome,
// dusty chrome or rust) is chosen first and lit once; the reflection
// belongs to the chrome layer only.
#include "aging/reveal.glsl"
#include "aging/layers.glsl"

float g_dust;
float g_rusted;
vec3 g_bent;

float surface_prepare() {
    float velocity = 1.0;
#ifdef HAS_DUST_MAP
    velocity = texture(u_dust_map, slot_uv(DUST_MAP_UV, u_dust_map_transform)).r;
#endif
    g_dust = grown(u_age, u_dust_rate * velocity);
    g_layer = AgingLayer(u_dust_color * g_dust, u_chrome_color * (1.0 - g_dust), u_chrome_shininess);
    g_rusted = 0.0;
    g_bent = vec3(0.0, 0.0, 1.0);
#ifdef HAS_RUST_MAP
    vec2 uv = slot_uv(RUST_MAP_UV, u_rust_map_transform);
    g_rusted = revealed(u_age, textureLod(u_rust_map, uv, 0.0).r * AGE_SPAN);
    if (g_rusted > 0.0) {
        g_layer = AgingLayer(u_rust_color, u_rust_specular, u_rust_shininess);
    }
    g_bent = normalize(vec3(-revealed_slope(u_rust_map, uv, u_age) * u_bump_scale, 1.0));  // damage stands out
#endif
    return 1.0;
}

// The environments' light along the reflection, new to old with age.
vec3 reflection(vec3 r) {
    vec3 seen = vec3(0.0);
#ifdef HAS_NEW_ENVIRONMENT
    seen = texture(u_new_environment, r).rgb;
#endif
#ifdef HAS_OLD_ENVIRONMENT
    seen = mix(seen, texture(u_old_environment, r).rgb, clamp(u_age / u_old_reflection_age, 0.0, 1.0));
#endif
    return seen;
}

vec3 surface_shade() {
#ifdef HAS_RUST_MAP
    vec2 uv = slot_uv(RUST_MAP_UV, u_rust_map_transform);
#else
    vec2 uv = v_texcoord_0;
#endif
    vec3 lit = shade_layers(g_layer.diffuse, g_bent, uv);
    vec3 n = normalize(tangent_frame(geometric_normal(), uv) * g_bent);
    vec3 r = reflect(-towards_viewer(v_world), n);
    return lit + u_chrome_color * (1.0 - g_dust) * (1.0 - g_rusted) * reflection(r) * v_occlusion;
}
