#pragma once
// Strand hair on camera-facing ribbons (geometry/hair.py). The strand's
// direction t is the ribbon's tangent; its normal n is the one square to t
// that faces the eye. Kajiya-Kay (1989): diffuse by the sine of t and the
// light, a highlight where t is square to the half vector, pow(sin(t, h), e)
// (its peak is the specular colour, as Scheuermann sets it). Option "marschner": Marschner's two lobes as
// Scheuermann (2004) shifts them, the reflection (R, the specular colour)
// towards the root and the transmitted-reflected one (TRT, tinted by the
// hair) towards the tip, by tilting t along n. Coverage fades across the
// ribbon and towards the tip, and with the strand's share of a ribbon
// widened to a pixel (render/mesh.vert.glsl); blended hair draws in the
// order-independent pass. In shadow maps a strand covers shadow_density of its texels (a
// dither), so the map's filter gives hair a shadow of that density.
#define SURFACE_LIGHT
#include "render/frame.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"
#include "lib/noise.glsl"
#include "render/environment.glsl"

vec3 g_color;
vec3 g_strand;

float surface_prepare() {
    // Clamped: with multisampling a pixel a thin ribbon covers only in part is shaded at its
    // centre, outside the ribbon, where the coordinates are extrapolated past their ends.
    float along = clamp(v_texcoord_0.y, 0.0, 1.0);  // 0 at the root, 1 at the tip
    g_color = mix(u_root_color, u_tip_color, along) * v_color.rgb;
#ifdef PASS_DEPTH
    if (interleaved_gradient_noise(gl_FragCoord.xy) >= u_shadow_density * v_ribbon_coverage) {
        discard;
    }
    return 1.0;
#else
    // Rounded across the strand; a strand narrower than its widened ribbon is its mean, 2/3, everywhere.
    float across = clamp(v_texcoord_0.x * 2.0 - 1.0, -1.0, 1.0);
    float rounded = mix(2.0 / 3.0, 1.0 - across * across, v_ribbon_coverage);
    return u_opacity * v_ribbon_coverage * (1.0 - u_tip_fade * along) * rounded;
#endif
}

// One highlight lobe about strand direction t: its cone of reflections holds h where t is square to h.
float strand_lobe(vec3 t, vec3 h, float exponent) {
    float t_h = dot(t, h);
    float sine = sqrt(max(1.0 - t_h * t_h, 0.0));
    return smoothstep(-1.0, 0.0, t_h) * pow(sine, exponent);
}

vec3 shifted(vec3 t, vec3 n, float shift) {
    return normalize(t + shift * n);
}

vec3 surface_light(vec3 n, vec3 l, vec3 v) {
    float t_l = dot(g_strand, l);
    float diffuse = sqrt(max(1.0 - t_l * t_l, 0.0)) * clamp(0.75 * dot(n, l) + 0.25, 0.0, 1.0);
    vec3 h = normalize(l + v);
    vec3 specular;
    if (u_shading == 1) {  // marschner
        specular = u_specular_color * strand_lobe(shifted(g_strand, n, u_primary_shift), h, u_specular_exponent)
                 + u_secondary_strength * g_color * strand_lobe(shifted(g_strand, n, u_secondary_shift), h,
                                                                u_secondary_exponent);
    } else {
        specular = u_specular_color * strand_lobe(g_strand, h, u_specular_exponent);
    }
    return g_color / PI * diffuse + specular;
}

vec3 surface_shade() {
    g_strand = normalize(v_tangent.xyz);
    vec3 v = towards_viewer(v_world);
    vec3 facing = v - g_strand * dot(g_strand, v);
    vec3 n = length(facing) > 1e-6 ? normalize(facing) : v;
    return g_color * ambient_diffuse(n) + direct_light(v_world, n, n, v);
}
