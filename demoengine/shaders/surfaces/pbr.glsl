#pragma once
// glTF 2.0 metallic-roughness. Direct light: (1 - F) * diffuse / pi + F * D * V
// per light, with shadows; a dielectric's F0 from its index of refraction
// (KHR_materials_ior) times its specular colour, and its Fresnel's weight
// (F90) its specular strength (KHR_materials_specular); a clear coat over it
// (KHR_materials_clearcoat: a dielectric GGX lobe of F0 0.04 on its own
// normal, dimming what lies under it by its Fresnel along v), compiled in
// only for materials that have one (HAS_CLEARCOAT, a feature parameter). Ambient: the view's environment (SH diffuse, the
// prefiltered specular cube and the split-sum table) or else the hemisphere
// (through the analytic split-sum fit), darkened by the occlusion map and
// the vertices' baked _OCCLUSION.
// Energy lost to single scattering is given back (rough metal would lose up
// to 60% of its light): in the ambient term Fdez-Aguera's multiple-scattering
// form ("A Multiple-Scattering Microfacet Model for Real-Time Image-based
// Lighting", 2019) from the split-sum table's two terms, with the diffuse
// taking what the specular leaves; in the direct term the GGX lobe scaled by
// 1 + f0 (1 / E - 1), E the lobe's directional albedo (Kulla-Conty, as
// Filament has it). A white surface in a uniform environment reflects the
// environment's radiance, metal or not, at every roughness.
// Transmission (KHR_materials_transmission, and KHR_materials_volume's
// thickness and absorption; HAS_TRANSMISSION, a feature parameter) turns
// that share of the dielectric's diffuse into light from behind it, tinted by
// the base colour, as the glTF Sample Viewer has it: the frame drawn before
// it refracted (render/transmission.glsl) and each light's lobe mirrored
// through the surface, weighted by what the specular leaves; with dispersion
// (KHR_materials_dispersion) each colour refracted by its own index.
// Sheen (KHR_materials_sheen; HAS_SHEEN) lays a Charlie lobe over the rest,
// dimming it by 1 - max(sheen colour) E(n.v), E the lobe's albedo
// (lib/sheen.glsl, render/sheen.py's table), as the Sample Viewer has it; its
// environment light is E times the irradiance (the Charlie lobe spreads over
// the hemisphere, as the Sample Viewer's Charlie-filtered cube does; the GGX
// cube at the sheen's roughness would show a highlight velvet does not have).
// Anisotropy (KHR_materials_anisotropy; HAS_ANISOTROPY) stretches the GGX
// lobe along a direction in the tangent frame (lib/anisotropy.glsl), the
// environment read along a bent normal's reflection.
// Iridescence (KHR_materials_iridescence; HAS_IRIDESCENCE) mixes a thin
// film's Fresnel at n.v (lib/iridescence.glsl) into the specular's, in the
// direct term and as the split sum's F0.
// Emission on top. Points and lines without normals are drawn in their base
// colour, unlit (UNLIT_PRIMITIVE), as glTF asks.
#include "render/frame.glsl"
#include "render/normal_map.glsl"
#include "lib/brdf.glsl"
#ifdef HAS_TRANSMISSION  // (what it includes is included above: an include is expanded once, defined or not)
#define SURFACE_LIGHT  // lights behind the surface shine through it
#include "render/transmission.glsl"
#endif
#ifdef HAS_SHEEN
#include "lib/sheen.glsl"
#endif
#ifdef HAS_ANISOTROPY
#include "lib/anisotropy.glsl"
#endif
#ifdef HAS_IRIDESCENCE
#include "lib/iridescence.glsl"
#endif
#include "render/direct_light.glsl"
#include "render/environment.glsl"

vec4 g_base;
vec3 g_diffuse_color;
vec3 g_f0;
vec3 g_f90;  // Fresnel at grazing: the dielectric's specular weight (KHR_materials_specular), 1 for metal
float g_alpha;
vec3 g_energy;  // the direct specular's multiple-scattering compensation
#ifdef HAS_CLEARCOAT
float g_coat;           // the clear coat's strength here (KHR_materials_clearcoat)
float g_coat_roughness;
vec3 g_coat_normal;     // the geometry's, or the coat's own normal map's
float g_coat_fresnel;   // what the coat reflects along v, which what lies under it does not receive
#endif
#ifdef HAS_TRANSMISSION
float g_transmission;  // the share of the diffuse that is light through the surface instead
vec3 g_through;        // what the light through it keeps: the dielectric's colour times the volume's transmittance
#endif
#ifdef HAS_IRIDESCENCE
float g_iridescence;    // the film's strength here
vec3 g_film_fresnel;    // its Fresnel along v
#endif
#ifdef HAS_ANISOTROPY
vec3 g_anisotropy_t;  // the direction the lobe is rougher along, on the surface
vec3 g_anisotropy_b;  // across it
float g_anisotropy;   // its strength here
#endif
#ifdef HAS_SHEEN
vec3 g_sheen_color;
float g_sheen_roughness;
float g_sheen_scaling;  // what the sheen leaves of the light of the layers under it
#endif

// The ambient light's weights from the split-sum terms (A, B) at n.v: the single-scattered specular
// (times the prefiltered radiance), and the multiple-scattered specular plus the diffuse (times the
// irradiance).
void ambient_weights(vec2 terms, out vec3 single, out vec3 scattered) {
    single = g_f0 * terms.x + g_f90 * terms.y;
    float lost = 1.0 - (terms.x + terms.y);
    vec3 f_average = g_f0 + (g_f90 - g_f0) / 21.0;
    vec3 multiple = single * f_average * lost / (1.0 - lost * f_average);
    scattered = multiple + g_diffuse_color * (1.0 - single - multiple);
}

vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    vec3 fresnel = f_schlick(g_f0, g_f90, clamp(dot(l, h), 0.0, 1.0));
#ifdef HAS_IRIDESCENCE
    fresnel = mix(fresnel, g_film_fresnel, g_iridescence);
#endif
    float n_dot_v = max(dot(n, v), 1e-4);
#ifdef HAS_ANISOTROPY
    float specular = ggx_anisotropic(n, l, v, h, g_anisotropy_t, g_anisotropy_b, g_alpha, g_anisotropy);
#else
    float specular = d_ggx(clamp(dot(n, h), 0.0, 1.0), g_alpha) *
                     v_smith_ggx_correlated(n_dot_v, clamp(dot(n, l), 0.0, 1.0), g_alpha);
#endif
    vec3 base = (1.0 - fresnel) * g_diffuse_color / PI + fresnel * specular * g_energy;
#ifdef HAS_SHEEN
    base = base * g_sheen_scaling + g_sheen_color * d_charlie(clamp(dot(n, h), 0.0, 1.0), g_sheen_roughness)
         * v_sheen(max(dot(n, l), 1e-4), n_dot_v, g_sheen_roughness);
#endif
#ifdef HAS_CLEARCOAT
    float coat_l = clamp(dot(g_coat_normal, l), 0.0, 1.0);
    float coat_alpha = g_coat_roughness * g_coat_roughness;
    float coat_fresnel = f_schlick(vec3(0.04), clamp(dot(v, h), 0.0, 1.0)).x;
    float coat = coat_fresnel * d_ggx(clamp(dot(g_coat_normal, h), 0.0, 1.0), coat_alpha)
               * v_smith_ggx_correlated(max(dot(g_coat_normal, v), 1e-4), coat_l, coat_alpha);
    // direct_light multiplies by the base's n.l: the coat lobe takes its own cosine instead
    return base * (1.0 - g_coat * g_coat_fresnel) + g_coat * coat * coat_l / max(dot(n, l), 1e-4);
#else
    return base;
#endif
}

#ifdef HAS_TRANSMISSION
// Reflected and transmitted light for light arriving along l, cosine included: lights behind the
// surface reach the viewer through it.
vec3 surface_light(vec3 n, vec3 l, vec3 v) {
    float n_dot_l = dot(n, l);
    vec3 reflected = n_dot_l > 0.0 ? surface_brdf(n, l, v, normalize(l + v)) * n_dot_l : vec3(0.0);
    vec3 through = g_transmission * g_through * transmitted_brdf(n, l, v, g_alpha, g_f0, g_f90, u_ior);
#ifdef HAS_SHEEN
    through *= g_sheen_scaling;
#endif
#ifdef HAS_CLEARCOAT
    through *= 1.0 - g_coat * g_coat_fresnel;
#endif
    return reflected + through;
}

// The transmission at this pixel: its share and what the light through keeps (the diffuse gives up
// that share); returns the volume's thickness here.
float prepare_transmission(vec3 n, vec3 v) {
    g_transmission = u_transmission;
#ifdef HAS_TRANSMISSION_MAP
    g_transmission *= texture(u_transmission_map, slot_uv(TRANSMISSION_MAP_UV, u_transmission_map_transform)).r;
#endif
    float thickness = u_thickness;
#ifdef HAS_THICKNESS_MAP
    thickness *= texture(u_thickness_map, slot_uv(THICKNESS_MAP_UV, u_thickness_map_transform)).g;
#endif
    float distance = length(transmission_ray(n, v, thickness, u_ior));
    g_through = g_diffuse_color * volume_transmittance(distance, u_attenuation_color, u_attenuation_distance);
    g_diffuse_color *= 1.0 - g_transmission;
    return thickness;
}
#endif

#ifdef HAS_IRIDESCENCE
// The thin film at this pixel: its strength and its Fresnel along v over the base's F0.
void prepare_iridescence(float n_dot_v) {
    g_iridescence = u_iridescence;
#ifdef HAS_IRIDESCENCE_MAP
    g_iridescence *= texture(u_iridescence_map, slot_uv(IRIDESCENCE_MAP_UV, u_iridescence_map_transform)).r;
#endif
    float thickness = u_iridescence_thickness_maximum;
#ifdef HAS_IRIDESCENCE_THICKNESS_MAP
    thickness = mix(u_iridescence_thickness_minimum, u_iridescence_thickness_maximum,
                    texture(u_iridescence_thickness_map, slot_uv(IRIDESCENCE_THICKNESS_MAP_UV,
                                                                 u_iridescence_thickness_map_transform)).g);
#endif
    g_film_fresnel = film_fresnel(u_iridescence_ior, n_dot_v, thickness, g_f0);
    if (thickness <= 0.0) {
        g_iridescence = 0.0;
    }
}
#endif

#ifdef HAS_ANISOTROPY
// The anisotropy at this pixel: its direction (the map's, else the tangent's, turned by the rotation)
// in the tangent frame of the normal map's coordinates, and its strength.
void prepare_anisotropy(vec3 n_geometric) {
    vec2 direction = vec2(1.0, 0.0);
    g_anisotropy = u_anisotropy_strength;
#ifdef HAS_ANISOTROPY_MAP
    vec3 texel = texture(u_anisotropy_map, slot_uv(ANISOTROPY_MAP_UV, u_anisotropy_map_transform)).rgb;
    direction = texel.xy * 2.0 - 1.0;
    g_anisotropy *= texel.b;
#endif
    g_anisotropy = clamp(g_anisotropy, 0.0, 1.0);
    float c = cos(u_anisotropy_rotation), s = sin(u_anisotropy_rotation);
    direction = mat2(c, s, -s, c) * direction;
#ifdef HAS_NORMAL_MAP
    vec2 uv = slot_uv(NORMAL_MAP_UV, u_normal_map_transform);
#else
    vec2 uv = v_texcoord_0;
#endif
    g_anisotropy_t = normalize(tangent_frame(n_geometric, uv) * vec3(direction, 0.0));
    g_anisotropy_b = cross(n_geometric, g_anisotropy_t);
}
#endif

#ifdef HAS_SHEEN
// The sheen at this pixel: its colour and roughness, and what it leaves of the layers under it.
void prepare_sheen(float n_dot_v) {
    g_sheen_color = u_sheen_color;
#ifdef HAS_SHEEN_COLOR_MAP
    g_sheen_color *= texture(u_sheen_color_map, slot_uv(SHEEN_COLOR_MAP_UV, u_sheen_color_map_transform)).rgb;
#endif
    g_sheen_roughness = u_sheen_roughness;
#ifdef HAS_SHEEN_ROUGHNESS_MAP
    g_sheen_roughness *= texture(u_sheen_roughness_map, slot_uv(SHEEN_ROUGHNESS_MAP_UV,
                                                                 u_sheen_roughness_map_transform)).a;
#endif
    g_sheen_roughness = clamp(g_sheen_roughness, MIN_SHEEN_ROUGHNESS, 1.0);
    float strongest = max(g_sheen_color.r, max(g_sheen_color.g, g_sheen_color.b));
    g_sheen_scaling = 1.0 - strongest * sheen_albedo(n_dot_v, g_sheen_roughness);
}
#endif

#ifdef HAS_CLEARCOAT
// The clear coat at this pixel: its strength, roughness and normal, and its Fresnel along v.
void prepare_clearcoat(vec3 n_geometric, vec3 v) {
    g_coat = u_clearcoat;
#ifdef HAS_CLEARCOAT_MAP
    g_coat *= texture(u_clearcoat_map, slot_uv(CLEARCOAT_MAP_UV, u_clearcoat_map_transform)).r;
#endif
    g_coat_roughness = u_clearcoat_roughness;
#ifdef HAS_CLEARCOAT_ROUGHNESS_MAP
    g_coat_roughness *= texture(u_clearcoat_roughness_map, slot_uv(CLEARCOAT_ROUGHNESS_MAP_UV,
                                                                   u_clearcoat_roughness_map_transform)).g;
#endif
    g_coat_roughness = clamp(g_coat_roughness, 0.045, 1.0);
    g_coat_normal = n_geometric;
#ifdef HAS_CLEARCOAT_NORMAL_MAP
    vec2 uv = slot_uv(CLEARCOAT_NORMAL_MAP_UV, u_clearcoat_normal_map_transform);
    g_coat_normal = perturb_normal(n_geometric, texture(u_clearcoat_normal_map, uv).xyz * 2.0 - 1.0, uv,
                                   u_clearcoat_normal_scale);
#endif
    g_coat_fresnel = f_schlick(vec3(0.04), max(dot(g_coat_normal, v), 1e-4)).x;
}

// What the coat adds to the ambient light (its split-sum specular) and lets through of the rest.
vec3 clearcoat_ambient(vec3 under, vec3 v, float occlusion) {
    float coat_n_v = max(dot(g_coat_normal, v), 1e-4);
    vec2 terms = split_sum(coat_n_v, g_coat_roughness);
    vec3 coat = (0.04 * terms.x + terms.y) * ambient_specular(reflect(-v, g_coat_normal), g_coat_roughness);
    return under * (1.0 - g_coat * g_coat_fresnel) + g_coat * coat * occlusion;
}
#endif

float surface_prepare() {
    g_base = u_base_color * v_color;
#ifdef HAS_BASE_COLOR_MAP
    g_base *= texture(u_base_color_map, slot_uv(BASE_COLOR_MAP_UV, u_base_color_map_transform));
#endif
    return g_base.a;
}

vec3 surface_shade() {
#ifdef UNLIT_PRIMITIVE
    return g_base.rgb;  // points and lines without normals: glTF draws them in their colour, unlit
#endif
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
    float specular = u_specular;
    vec3 specular_color = u_specular_color;
#ifdef HAS_SPECULAR_MAP
    specular *= texture(u_specular_map, slot_uv(SPECULAR_MAP_UV, u_specular_map_transform)).a;
#endif
#ifdef HAS_SPECULAR_COLOR_MAP
    specular_color *= texture(u_specular_color_map, slot_uv(SPECULAR_COLOR_MAP_UV, u_specular_color_map_transform)).rgb;
#endif
    float reflectance = (u_ior - 1.0) / (u_ior + 1.0);  // KHR_materials_ior: 0.04 at 1.5
    vec3 dielectric_f0 = min(reflectance * reflectance * specular_color, vec3(1.0)) * specular;
    g_f0 = mix(dielectric_f0, g_base.rgb, metallic);
    g_f90 = mix(vec3(specular), vec3(1.0), metallic);
    vec2 terms = split_sum(n_dot_v, roughness);
    g_energy = 1.0 + g_f0 * (1.0 / max(terms.x + terms.y, 1e-3) - 1.0);
#ifdef HAS_CLEARCOAT
    prepare_clearcoat(n_geometric, v);
#endif
#ifdef HAS_TRANSMISSION
    float thickness = prepare_transmission(n, v);
#endif
#ifdef HAS_SHEEN
    prepare_sheen(n_dot_v);
#endif
#ifdef HAS_IRIDESCENCE
    prepare_iridescence(n_dot_v);
#endif
#ifdef HAS_ANISOTROPY
    prepare_anisotropy(n_geometric);
    vec3 reflected = reflect(-v, anisotropic_bent_normal(n, v, g_anisotropy_b, roughness, g_anisotropy));
#else
    vec3 reflected = reflect(-v, n);
#endif
    vec3 color = direct_light(v_world, n, n_geometric, v);

    vec3 single, scattered;
#ifdef HAS_IRIDESCENCE
    g_f0 = mix(g_f0, g_film_fresnel, g_iridescence);  // the split sum's F0: the Sample Viewer's mix
#endif
    ambient_weights(terms, single, scattered);
    vec3 ambient = scattered * ambient_diffuse(ambient_normal(n, n_geometric))
                 + single * ambient_specular(reflected, roughness);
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
    vec3 under = ambient * occlusion;
#ifdef HAS_TRANSMISSION
    under += g_transmission * (1.0 - single) * g_through
           * refracted_radiance(v_world, n, v, thickness, roughness, u_ior, u_dispersion);
#endif
#ifdef HAS_SHEEN
    under = under * g_sheen_scaling + g_sheen_color * sheen_albedo(n_dot_v, g_sheen_roughness)
          * ambient_diffuse(ambient_normal(n, n_geometric)) * occlusion;
#endif
    under += emission;
#ifdef HAS_CLEARCOAT
    return color + clearcoat_ambient(under, v, occlusion);
#else
    return color + under;
#endif
}
