#pragma once
// Lambert diffuse plus an energy-normalized Blinn-Phong lobe,
// (n + 8) / (8 pi) * specular * (N.H)^n, for every light, with shadows and
// the ambient hemisphere or the view's environment (whose prefiltered cube
// also gives the highlight's reflection, at the GGX roughness of the same
// width, sqrt(2 / (n + 2))), darkened by the vertices' baked _OCCLUSION;
// tangent-space normal mapping.
#include "render/frame.glsl"
#include "render/normal_map.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"
#include "render/environment.glsl"

vec4 g_albedo;

vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    float normalization = (u_shininess + 8.0) / (8.0 * PI);
    return g_albedo.rgb / PI + u_specular * normalization * pow(max(dot(n, h), 0.0), u_shininess);
}

float surface_prepare() {
    g_albedo = vec4(u_diffuse, u_opacity) * v_color;
#ifdef HAS_DIFFUSE_MAP
    g_albedo *= texture(u_diffuse_map, slot_uv(DIFFUSE_MAP_UV, u_diffuse_map_transform));
#endif
    return g_albedo.a;
}

vec3 surface_shade() {
    vec3 n_geometric = geometric_normal();
    vec3 n = shading_normal(n_geometric);
    vec3 v = towards_viewer(v_world);
    vec3 ambient = g_albedo.rgb * ambient_diffuse(ambient_normal(n, n_geometric));
#ifdef HAS_ENVIRONMENT
    ambient += u_specular * environment_specular(reflect(-v, n), sqrt(sqrt(2.0 / (u_shininess + 2.0))));
#endif
    return ambient * v_occlusion + direct_light(v_world, n, n_geometric, v);
}
