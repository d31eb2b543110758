#pragma once
// A colour times the vertex colour and an optional texture; no lighting.

vec4 g_color;

float surface_prepare() {
    g_color = u_color * v_color;
#ifdef HAS_COLOR_MAP
    g_color *= texture(u_color_map, slot_uv(COLOR_MAP_UV, u_color_map_transform));
#endif
    return g_color.a;
}

vec3 surface_shade() {
    return g_color.rgb;
}
