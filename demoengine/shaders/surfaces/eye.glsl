#pragma once
// An eye: a sphere whose texture coordinate v runs from the pupil's centre
// (the front pole, v = 0) backwards, so the angle from the gaze is v pi.
// Iris, pupil and sclera are drawn by that angle: the iris within
// iris_angle, streaked by angle around the gaze and darkened to a limbal
// ring at its rim, the pupil within pupil_angle; a little redness where the
// sclera meets the iris's shadow. The cornea over it is a clear coat: a
// sharp GGX reflection of the environment and the lights (the highlight
// that makes an eye look wet), with Schlick's Fresnel at its index 1.376.
#include "render/frame.glsl"
#include "render/direct_light.glsl"
#include "lib/brdf.glsl"
#include "render/environment.glsl"

vec3 g_albedo;
float g_cornea_alpha;
const float CORNEA_F0 = 0.025;

vec3 surface_brdf(vec3 n, vec3 l, vec3 v, vec3 h) {
    vec3 fresnel = f_schlick(vec3(CORNEA_F0), clamp(dot(l, h), 0.0, 1.0));
    float lobe = d_ggx(clamp(dot(n, h), 0.0, 1.0), g_cornea_alpha) *
                 v_smith_ggx_correlated(max(dot(n, v), 1e-4), clamp(dot(n, l), 0.0, 1.0), g_cornea_alpha);
    return (1.0 - fresnel) * g_albedo / PI + fresnel * lobe;
}

float surface_prepare() {
    float angle = v_texcoord_0.y * PI;
    float around = v_texcoord_0.x * 2.0 * PI;
    float streaks = 0.75 + 0.25 * sin(around * 41.0) * sin(around * 17.0 + 1.3);
    float rim = smoothstep(u_iris_angle * 0.7, u_iris_angle, angle);
    vec3 iris = u_iris_color * mix(streaks, 0.35, rim) * (0.6 + 0.4 * smoothstep(u_pupil_angle,
                                                                               u_pupil_angle * 1.8, angle));
    vec3 sclera = mix(u_sclera_color * vec3(1.0, 0.8, 0.78), u_sclera_color,
                      smoothstep(u_iris_angle, u_iris_angle * 2.2, angle));
    g_albedo = mix(iris, sclera, smoothstep(u_iris_angle - 0.02, u_iris_angle + 0.02, angle));
    g_albedo *= smoothstep(u_pupil_angle - 0.015, u_pupil_angle + 0.015, angle);  // the pupil: black
    return 1.0;
}

vec3 surface_shade() {
    vec3 n_geometric = geometric_normal();
    vec3 v = towards_viewer(v_world);
    g_cornea_alpha = max(u_cornea_roughness * u_cornea_roughness, 2e-3);
    float n_dot_v = max(dot(n_geometric, v), 1e-4);
    vec2 split = split_sum(n_dot_v, u_cornea_roughness);
    vec3 ambient = g_albedo * ambient_diffuse(n_geometric)
                 + (CORNEA_F0 * split.x + split.y) * ambient_specular(reflect(-v, n_geometric), u_cornea_roughness);
    return ambient + direct_light(v_world, n_geometric, n_geometric, v);
}
