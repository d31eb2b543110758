#version 410 core
// glTF 2.0 metallic-roughness. Direct light: (1 - F) * diffuse / pi + F * D * V
// per light, with shadows. Ambient: the hemisphere, diffuse by the normal and
// specular by the reflection vector through the analytic split-sum BRDF,
// darkened by the occlusion map. Emission on top.
#include "render/frame.glsl"
#include "render/normal_map.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"

uniform vec4 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
uniform vec3 u_emissive;
uniform float u_emissive_strength;
uniform float u_occlusion_strength;
#ifdef HAS_BASE_COLOR_MAP
uniform sampler2D u_base_color_map;
uniform mat3 u_base_color_map_transform;
#endif
#ifdef HAS_METALLIC_ROUGHNESS_MAP
uniform sampler2D u_metallic_roughness_map;
uniform mat3 u_metallic_roughness_map_transform;
#endif
#ifdef HAS_OCCLUSION_MAP
uniform sampler2D u_occlusion_map;
uniform mat3 u_occlusion_map_transform;
#endif
#ifdef HAS_EMISSIVE_MAP
uniform sampler2D u_emissive_map;
uniform mat3 u_emissive_map_transform;
#endif

layout(location = 0) out vec4 frag_color;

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

void main() {
    vec4 base = u_base_color * v_color;
#ifdef HAS_BASE_COLOR_MAP
    base *= texture(u_base_color_map, slot_uv(BASE_COLOR_MAP_UV, u_base_color_map_transform));
#endif
    float coverage = surface_alpha(base.a);
    float metallic = u_metallic;
    float roughness = u_roughness;
#ifdef HAS_METALLIC_ROUGHNESS_MAP
    vec4 mr = texture(u_metallic_roughness_map, slot_uv(METALLIC_ROUGHNESS_MAP_UV, u_metallic_roughness_map_transform));
    roughness *= mr.g;
    metallic *= mr.b;
#endif
    roughness = clamp(roughness, 0.045, 1.0);
    float alpha = roughness * roughness;

    vec3 n_geometric = geometric_normal();
    vec3 n = shading_normal(n_geometric);
    vec3 v = normalize(u_camera.xyz - v_world);
    float n_dot_v = max(dot(n, v), 1e-4);
    vec3 diffuse_color = base.rgb * (1.0 - metallic);
    vec3 f0 = mix(vec3(0.04), base.rgb, metallic);
    g_diffuse_color = diffuse_color;
    g_f0 = f0;
    g_alpha = alpha;
    vec3 color = direct_light(v_world, n, n_geometric, v);

    vec2 env = env_brdf_approx(n_dot_v, roughness);
    vec3 ambient = diffuse_color * ambient_radiance(n) + (f0 * env.x + env.y) * ambient_radiance(reflect(-v, n));
    float occlusion = 1.0;
#ifdef HAS_OCCLUSION_MAP
    occlusion = 1.0 + u_occlusion_strength *
        (texture(u_occlusion_map, slot_uv(OCCLUSION_MAP_UV, u_occlusion_map_transform)).r - 1.0);
#endif
    color += ambient * occlusion;

    vec3 emission = u_emissive * u_emissive_strength;
#ifdef HAS_EMISSIVE_MAP
    emission *= texture(u_emissive_map, slot_uv(EMISSIVE_MAP_UV, u_emissive_map_transform)).rgb;
#endif
    frag_color = vec4(color + emission, coverage);
}
