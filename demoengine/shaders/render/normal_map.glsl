#pragma once
// The shading normal of a surface with a normal_map slot and a normal_scale
// parameter: the geometric normal, perturbed by the map when there is one.
#include "render/surface.glsl"

vec3 shading_normal(vec3 n_geometric) {
#ifdef HAS_NORMAL_MAP
    vec2 uv = slot_uv(NORMAL_MAP_UV, u_normal_map_transform);
    return perturb_normal(n_geometric, texture(u_normal_map, uv).xyz * 2.0 - 1.0, uv, u_normal_scale);
#else
    return n_geometric;
#endif
}
