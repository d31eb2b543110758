#version 410 core
// Lambert diffuse plus an energy-normalized Blinn-Phong lobe,
// (n + 8) / (8 pi) * specular * (N.H)^n, for every light, with shadows and
// the ambient hemisphere; tangent-space normal mapping.
#include "render/frame.glsl"
#include "render/normal_map.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"

uniform vec3 u_diffuse;
uniform vec3 u_specular;
uniform float u_shininess;
uniform float u_opacity;
#ifdef HAS_DIFFUSE_MAP
uniform sampler2D u_diffuse_map;
uniform mat3 u_diffuse_map_transform;
#endif

layout(location = 0) out vec4 frag_color;

vec3 g_albedo;

vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    float normalization = (u_shininess + 8.0) / (8.0 * PI);
    return g_albedo / PI + u_specular * normalization * pow(max(dot(n, h), 0.0), u_shininess);
}

void main() {
    vec3 n_geometric = geometric_normal();
    vec4 albedo = vec4(u_diffuse, u_opacity) * v_color;
#ifdef HAS_DIFFUSE_MAP
    albedo *= texture(u_diffuse_map, slot_uv(DIFFUSE_MAP_UV, u_diffuse_map_transform));
#endif
    float coverage = surface_alpha(albedo.a);
    vec3 n = shading_normal(n_geometric);
    vec3 v = normalize(u_camera.xyz - v_world);
    g_albedo = albedo.rgb;
    vec3 color = albedo.rgb * ambient_radiance(n) + direct_light(v_world, n, n_geometric, v);
    frag_color = vec4(color, coverage);
}
