#version 410 core
// Blinn-Phong with a hemispheric ambient term and one shadowed directional
// light, in linear HDR. The albedo texture is sRGB, decoded by the sampler.
#include "lib/shadow.glsl"

uniform sampler2D u_albedo;
uniform sampler2DShadow u_shadow_map;
uniform vec3 u_tint;
uniform vec2 u_uv_scale;
uniform vec3 u_light_direction;   // towards the light
uniform vec3 u_light_color;
uniform vec3 u_sky_color;
uniform vec3 u_ground_color;
uniform vec3 u_camera_position;
uniform float u_specular;
uniform float u_shininess;
uniform float u_shadow_radius;    // in shadow-map texels

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_light_clip;

layout(location = 0) out vec4 frag_color;

void main() {
    vec3 n = normalize(v_normal);
    vec3 l = normalize(u_light_direction);
    vec3 v = normalize(u_camera_position - v_world);
    vec3 h = normalize(l + v);
    vec3 albedo = texture(u_albedo, v_uv * u_uv_scale).rgb * u_tint;

    float n_dot_l = max(dot(n, l), 0.0);
    float lit = n_dot_l > 0.0
        ? shadow_pcf(u_shadow_map, v_light_clip.xyz / v_light_clip.w, u_shadow_radius, gl_FragCoord.xy)
        : 0.0;
    vec3 ambient = mix(u_ground_color, u_sky_color, n.y * 0.5 + 0.5) * albedo;
    vec3 diffuse = albedo * n_dot_l;
    vec3 specular = vec3(u_specular * pow(max(dot(n, h), 0.0), u_shininess) * n_dot_l);
    frag_color = vec4(ambient + (diffuse + specular) * u_light_color * lit, 1.0);
}
