#pragma once
// Dawn's skin as the GeForce FX talk wrote it ("Skin Shader Algorithm"):
//   world normal  = tangent-to-world frame * bump map (tangent space)
//   diffuse light = irradiance cube (by the normal)
//   specular      = specular cube (by the reflected eye ray)
//   pass-through  = hilight cube (by the eye ray: light from behind the skin)
//   blood amount  = dot(blood transmission map, (V.N, 1-V.N, (V.N)^k, (1-V.N)^k))
//   diffuse colour  = mix(colour map, blood colour map, blood amount)
//   specular colour = mix(front specular, side specular, dot(specular_terms, terms))
//   colour = occlusion * (diffuse light * diffuse colour + specular light *
//            specular colour + pass-through light)
// The view-angle terms come from the interpolated normal, unbumped, as the
// seed's vertex stage computed them; occlusion is the vertex's _OCCLUSION
// (the seed packed it in the normal's w). Without an environment the cubes'
// light comes from the ambient hemisphere; the frame's punctual lights add a
// Lambert term on the diffuse colour and a GGX lobe on the specular colour,
// unoccluded (shadow maps occlude them).
#include "render/frame.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"
#include "render/environment.glsl"

vec4 g_color;        // rgb: colour, a: front specular
vec4 g_bump;         // rgb: tangent-space normal, a: side specular
vec3 g_diffuse_color;
float g_specular_color;

vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    float alpha = max(u_specular_roughness * u_specular_roughness, 2e-3);
    float specular = d_ggx(clamp(dot(n, h), 0.0, 1.0), alpha) *
                     v_smith_ggx_correlated(max(dot(n, v), 1e-4), clamp(dot(n, l), 0.0, 1.0), alpha);
    return g_diffuse_color / PI + g_specular_color * specular;
}

float surface_prepare() {
    g_color = vec4(u_color, u_front_specular) * vec4(v_color.rgb, 1.0);
#ifdef HAS_COLOR_MAP
    g_color *= texture(u_color_map, slot_uv(COLOR_MAP_UV, u_color_map_transform));
#endif
    return 1.0;
}

// The seed's blood transmission terms (V.N, 1 - V.N, (V.N)^k, (1 - V.N)^k).
vec4 blood_terms(float v_dot_n) {
    float c = clamp(v_dot_n, 0.0, 1.0);
    return vec4(c, 1.0 - c, pow(c, u_blood_power), pow(1.0 - c, u_blood_power));
}

vec3 surface_shade() {
    vec3 n_geometric = geometric_normal();
    vec3 to_eye = to_viewer(v_world);
#if defined(HAS_ENVIRONMENT)
    vec3 v = u_normalization_cube ? normalize_by_cube(to_eye) : normalize(to_eye);
#else
    vec3 v = normalize(to_eye);
#endif
    g_bump = vec4(0.5, 0.5, 1.0, u_side_specular);
#ifdef HAS_BUMP_MAP
    vec2 bump_uv = slot_uv(BUMP_MAP_UV, u_bump_map_transform);
    g_bump = texture(u_bump_map, bump_uv) * vec4(1.0, 1.0, 1.0, u_side_specular);
    vec3 n = perturb_normal(n_geometric, g_bump.rgb * 2.0 - 1.0, bump_uv, u_bump_scale);
#else
    vec3 n = n_geometric;
#endif
    vec4 terms = blood_terms(dot(v, n_geometric));

    vec4 transmission = u_blood_transmission;
#ifdef HAS_BLOOD_TRANSMISSION_MAP
    transmission *= texture(u_blood_transmission_map, slot_uv(BLOOD_TRANSMISSION_MAP_UV,
                                                              u_blood_transmission_map_transform));
#endif
    vec3 blood = u_blood_color;
#ifdef HAS_BLOOD_COLOR_MAP
    blood *= texture(u_blood_color_map, slot_uv(BLOOD_COLOR_MAP_UV, u_blood_color_map_transform)).rgb;
#endif
    float blood_amount = clamp(dot(transmission, terms), 0.0, 1.0);
    g_diffuse_color = mix(g_color.rgb, blood, blood_amount);
    g_specular_color = mix(g_color.a, g_bump.a, clamp(dot(u_specular_terms, terms), 0.0, 1.0));

    vec3 eye_ray = -v;
    vec3 reflected = reflect(eye_ray, n);
#ifdef HAS_ENVIRONMENT
    vec3 diffuse_light = environment_diffuse(n);
    vec3 specular_light = environment_specular(reflected, u_specular_roughness);
    vec3 pass_through = environment_hilight(eye_ray);
#else
    vec3 diffuse_light = ambient_radiance(n);
    vec3 specular_light = ambient_radiance(reflected);
    vec3 pass_through = ambient_radiance(eye_ray);
#endif
    float occlusion = occlusion_at_strength(v_occlusion, u_occlusion_strength);
    vec3 environment = diffuse_light * g_diffuse_color + specular_light * g_specular_color
                     + pass_through * u_pass_through;
    return occlusion * environment + direct_light(v_world, n, n_geometric, v);
}
