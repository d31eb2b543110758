#pragma once
// glTF 2.0 metallic-roughness. Direct light: (1 - F) * diffuse / pi + F * D * V
// per light, with shadows. Ambient: the view's environment (SH diffuse, the
// prefiltered specular cube and the split-sum table) or else the hemisphere
// (through the analytic split-sum fit), darkened by the occlusion map and
// the vertices' baked _OCCLUSION.
// Emission on top.
#include "render/frame.glsl"
#include "render/normal_map.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"
#include "render/environment.glsl"

vec4 g_base;
vec3 g_diffuse_color;
vec3 g_f0;
float g_alpha;

vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    vec3 fresnel = f_schlick(g_f0, clamp(dot(l, h), 0.0, 1.0));
    float n_dot_v = max(dot(n, v), 1e-4);
    float specular = d_ggx(clamp(dot(n, h), 0.0, 1.0), g_alpha) *
                     v_smith_ggx_correlated(n_dot_v, clamp(dot(n, l), 0.0, 1.0), g_alpha);
    return (1.0 - fresnel) * g_diffuse_color / PI + fresnel * specular;
}

float surface_prepare() {
    g_base = u_base_color * v_color;
#ifdef HAS_BASE_COLOR_MAP
    g_base *= texture(u_base_color_map, slot_uv(BASE_COLOR_MAP_UV, u_base_color_map_transform));
#endif
    return g_base.a;
}

vec3 surface_shade() {
    float metallic = u_metallic;
    float roughness = u_roughness;
#ifdef HAS_METALLIC_ROUGHNESS_MAP
    vec4 mr = texture(u_metallic_roughness_map, slot_uv(METALLIC_ROUGHNESS_MAP_UV, u_metallic_roughness_map_transform));
    roughness *= mr.g;
    metallic *= mr.b;
#endif
    roughness = clamp(roughness, 0.045, 1.0);
    g_alpha = roughness * roughness;

    vec3 n_geometric = geometric_normal();
    vec3 n = shading_normal(n_geometric);
    vec3 v = towards_viewer(v_world);
    float n_dot_v = max(dot(n, v), 1e-4);
    g_diffuse_color = g_base.rgb * (1.0 - metallic);
    g_f0 = mix(vec3(0.04), g_base.rgb, metallic);
    vec3 color = direct_light(v_world, n, n_geometric, v);

    vec2 env = ambient_brdf(n_dot_v, roughness);
    vec3 ambient = g_diffuse_color * ambient_diffuse(ambient_normal(n, n_geometric))
                 + (g_f0 * env.x + env.y) * ambient_specular(reflect(-v, n), roughness);
    float occlusion = v_occlusion;  // baked per vertex (_OCCLUSION), 1 without
#ifdef HAS_OCCLUSION_MAP
    occlusion *= occlusion_at_strength(texture(u_occlusion_map, slot_uv(OCCLUSION_MAP_UV,
                                                                        u_occlusion_map_transform)).r,
                                       u_occlusion_strength);
#endif
    vec3 emission = u_emissive * u_emissive_strength;
#ifdef HAS_EMISSIVE_MAP
    emission *= texture(u_emissive_map, slot_uv(EMISSIVE_MAP_UV, u_emissive_map_transform)).rgb;
#endif
    return color + ambient * occlusion + emission;
}
