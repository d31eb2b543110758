#version 430 core
// One mip level of a filtered environment cube, every face (z of the work
// group). LOBE_GGX: the split-sum prefilter of GGX at u_roughness (Karis
// 2013: n = v = r, samples weighted by n.l), the specular cube's levels.
// LOBE_COSINE_POWER: the mean of the environment over a cos^u_power lobe,
// the seed's "hilight" cube. Either way each sample reads the source at the
// mip whose texel matches the sample's share of the lobe (filtered importance
// sampling, Colbert and Krivanek 2007), so few samples give no speckles; no
// bias on that mip (a bias of +1 blurred the rough levels 10-25% flatter than
// the lobe, as a linear environment shows), and the caller gives the small,
// rough levels more samples.
#include "ibl/sampling.glsl"
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;
layout(rgba16f, binding = 0) writeonly uniform imageCube u_target;
uniform samplerCube u_source;
uniform int u_size;
uniform int u_source_size;
uniform int u_samples;
uniform float u_roughness;
uniform float u_power;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    int face = int(gl_GlobalInvocationID.z);
    if (texel.x >= u_size || texel.y >= u_size) {
        return;
    }
    vec3 n = cube_texel_direction(face, texel, u_size);
    float texel_solid_angle = 4.0 * PI / (6.0 * float(u_source_size * u_source_size));
    mat3 frame = frame_about(n);
    vec3 sum = vec3(0.0);
    float weight = 0.0;
#ifdef LOBE_GGX
    float alpha = u_roughness * u_roughness;
    if (alpha < 1e-4) {
        imageStore(u_target, ivec3(texel, face), vec4(textureLod(u_source, n, 0.0).rgb, 1.0));
        return;
    }
#endif
    for (int i = 0; i < u_samples; ++i) {
        vec2 xi = hammersley(uint(i), uint(u_samples));
#ifdef LOBE_GGX
        vec3 h = sample_ggx(xi, alpha, frame);
        vec3 l = 2.0 * dot(n, h) * h - n;
        float n_dot_l = dot(n, l);
        if (n_dot_l <= 0.0) {
            continue;
        }
        float pdf = d_ggx(clamp(dot(n, h), 0.0, 1.0), alpha) * 0.25;  // D (n.h) / (4 v.h), with v = n
        float sample_weight = n_dot_l;
#else
        vec3 l = sample_cosine_power(xi, u_power, frame);
        float pdf = (u_power + 1.0) / (2.0 * PI) * pow(max(dot(n, l), 0.0), u_power);
        float sample_weight = 1.0;
#endif
        float sample_solid_angle = 1.0 / (float(u_samples) * max(pdf, 1e-6));
        float lod = max(0.5 * log2(sample_solid_angle / texel_solid_angle), 0.0);
        sum += textureLod(u_source, l, lod).rgb * sample_weight;
        weight += sample_weight;
    }
    imageStore(u_target, ivec3(texel, face), vec4(sum / max(weight, 1e-6), 1.0));
}
