#pragma once
// Time Machine's glass: a headlight lens that fogs with the years. What is
// behind it (the lamp's reflector, as an interior cube map seen through the
// lens along the eye ray) is scattered more as it fogs (read from a coarser
// level of the cube's mip chain, up to fog_blur levels), milked towards the
// fog's colour, and the lens loses its highlight; the fogging grows by a
// velocity map. What is around the glass is reflected by Schlick's Fresnel
// (the surroundings cube, when its slot is filled; what comes through gives
// way to it), blurred and dimmed by the fog as well. Opaque: the interior
// stands for what is behind.
#include "aging/reveal.glsl"
#include "aging/layers.glsl"

float g_fog;

float surface_prepare() {
    float velocity = 1.0;
#ifdef HAS_FOG_MAP
    velocity = texture(u_fog_map, slot_uv(FOG_MAP_UV, u_fog_map_transform)).r;
#endif
    g_fog = grown(u_age, u_fog_rate * velocity);
    g_layer = AgingLayer(u_fog_color * g_fog, u_glass_specular * (1.0 - g_fog),
                         exp2(mix(log2(u_glass_shininess), log2(max(1.0, u_glass_shininess * 0.1)), g_fog)));
    return 1.0;
}

// What is behind the lens along the eye ray, scattered by the fog.
vec3 behind(vec3 through) {
#ifdef HAS_INTERIOR
    return textureLod(u_interior, through, g_fog * u_fog_blur).rgb * u_interior_tint;
#else
    return vec3(0.0);
#endif
}

vec3 surface_shade() {
    vec3 v = towards_viewer(v_world);
    vec3 seen = behind(-v);
#ifdef HAS_SURROUNDINGS
    vec3 n = geometric_normal();
    vec3 fresnel = u_glass_specular + (1.0 - u_glass_specular) * pow(1.0 - clamp(dot(n, v), 0.0, 1.0), 5.0);
    seen = mix(seen, textureLod(u_surroundings, reflect(-v, n), g_fog * u_fog_blur).rgb, fresnel);
#endif
    return shade_layers(g_layer.diffuse, vec3(0.0, 0.0, 1.0), v_texcoord_0) + seen * (1.0 - g_fog);
}
