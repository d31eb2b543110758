#pragma once
// The Ogre demo's skin: colour, bump, specular and shadow maps, with
// Blinn's bump mapping as the 2003 demo did it: the normal perturbed along
// the tangent and binormal by the bump map's x and y,
//   n' = normalize(n + bump_scale * (bx * t + by * b)),
// rather than a tangent-space normal map. Lambert diffuse and an
// energy-normalized Blinn-Phong highlight for every light, with shadows; the
// ambient light (hemisphere or environment) darkened by the vertices' baked
// _OCCLUSION, as Ogre's per-vertex occlusion did.
#include "render/frame.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"
#include "render/environment.glsl"

vec3 g_albedo;
vec3 g_specular;

vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    float normalization = (u_shininess + 8.0) / (8.0 * PI);
    return g_albedo / PI + g_specular * normalization * pow(max(dot(n, h), 0.0), u_shininess);
}

float surface_prepare() {
    g_albedo = u_color * v_color.rgb;
#ifdef HAS_COLOR_MAP
    g_albedo *= texture(u_color_map, slot_uv(COLOR_MAP_UV, u_color_map_transform)).rgb;
#endif
    g_specular = u_specular;
#ifdef HAS_SPECULAR_MAP
    g_specular *= texture(u_specular_map, slot_uv(SPECULAR_MAP_UV, u_specular_map_transform)).rgb;
#endif
    return 1.0;
}

// Blinn's perturbation: the bump's (x, y) in [-1, 1] along the tangent frame.
vec3 blinn_bump(vec3 n, vec2 bump, vec2 uv) {
    mat3 frame = tangent_frame(n, uv);
    return normalize(n + u_bump_scale * (bump.x * normalize(frame[0]) + bump.y * normalize(frame[1])));
}

vec3 surface_shade() {
    vec3 n_geometric = geometric_normal();
    vec3 n = n_geometric;
#ifdef HAS_BUMP_MAP
    vec2 uv = slot_uv(BUMP_MAP_UV, u_bump_map_transform);
    n = blinn_bump(n_geometric, texture(u_bump_map, uv).xy * 2.0 - 1.0, uv);
#endif
    vec3 v = towards_viewer(v_world);
    vec3 ambient = g_albedo * ambient_diffuse(ambient_normal(n, n_geometric)) * v_occlusion;
    return ambient + direct_light(v_world, n, n_geometric, v);
}
