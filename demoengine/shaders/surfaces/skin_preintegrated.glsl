#pragma once
// Pre-integrated subsurface scattering (Penner and Borshukov 2011). A
// punctual light's diffuse term is read from a table of skin's diffusion
// profile integrated over a ring of the surface's curvature, by n.l and
// curvature, so light bleeds red past the terminator where the surface
// bends fast; each colour channel sees the normal map blurred by its own
// amount (red scatters furthest). The environment's diffuse light is the
// same profile on a sphere of that curvature, which scales its SH bands.
// Curvature is the vertices' _CURVATURE (1 / scene units) or else the
// normal's change across the pixel over the position's. Specular: GGX with
// Schlick's Fresnel for the lights, the split-sum cube for the environment;
// its grazing reflectance is 50 f0 at most 1 (Filament's), so specular 0 is none.
#define SURFACE_LIGHT
#include "render/frame.glsl"
#include "render/normal_map.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"
#include "render/environment.glsl"
#include "skin/scattering.glsl"

vec3 g_albedo;
vec3 g_n_geometric;
float g_curvature;   // 1/mm
float g_alpha;
float g_f90;

float curvature_mm(vec3 n_geometric) {
#ifdef HAS_CURVATURE
    float curvature = v_curvature;
#else
    float curvature = length(fwidth(n_geometric)) / max(length(fwidth(v_world)), 1e-12);
#endif
    return curvature * u_curvature_scale / u_millimetres_per_unit;
}

vec3 surface_light(vec3 n, vec3 l, vec3 v) {
    vec3 diffuse;
    for (int c = 0; c < 3; ++c) {
        vec3 n_c = normalize(mix(n, g_n_geometric, u_normal_blur[c]));
        diffuse[c] = scattered_cosine(dot(n_c, l), g_curvature)[c];
    }
    float n_dot_l = dot(n, l);
    vec3 specular = vec3(0.0);
    if (n_dot_l > 0.0) {
        vec3 h = normalize(l + v);
        float fresnel = u_specular + (g_f90 - u_specular) * pow(1.0 - clamp(dot(l, h), 0.0, 1.0), 5.0);
        specular = vec3(fresnel) *
                   d_ggx(clamp(dot(n, h), 0.0, 1.0), g_alpha) *
                   v_smith_ggx_correlated(max(dot(n, v), 1e-4), n_dot_l, g_alpha) * n_dot_l;
    }
    return g_albedo / PI * diffuse + specular;
}

float surface_prepare() {
    g_albedo = u_color * v_color.rgb;
#ifdef HAS_COLOR_MAP
    g_albedo *= texture(u_color_map, slot_uv(COLOR_MAP_UV, u_color_map_transform)).rgb;
#endif
    return 1.0;
}

vec3 surface_shade() {
    g_n_geometric = geometric_normal();
    vec3 n = shading_normal(g_n_geometric);
    vec3 v = towards_viewer(v_world);
    float roughness = clamp(u_roughness, 0.045, 1.0);
    g_alpha = roughness * roughness;
    g_curvature = curvature_mm(g_n_geometric);
    g_f90 = clamp(50.0 * u_specular, 0.0, 1.0);

    vec3 k1, k2;
    scattering_bands(g_curvature, k1, k2);
    vec2 split = split_sum(max(dot(n, v), 1e-4), roughness);
    vec3 ambient = g_albedo * ambient_diffuse_bands(n, k1, k2)
                 + (u_specular * split.x + g_f90 * split.y) * ambient_specular(reflect(-v, n), roughness);
    float occlusion = occlusion_at_strength(v_occlusion, u_occlusion_strength);
    return occlusion * ambient + direct_light(v_world, n, g_n_geometric, v);
}
