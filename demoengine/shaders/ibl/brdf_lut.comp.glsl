#version 430 core
// The split-sum environment BRDF (Karis 2013), with the height-correlated
// Smith visibility the direct lights use (lib/brdf.glsl): texel (n.v, roughness)
// holds (A, B) with the specular integral of a white environment = f0 A + B.
// Row y is perceptual roughness y / (size - 1), column x is n.v = x / (size - 1)
// (at least 1e-3), so the table's ends are exactly 0 and 1 (roughness 1 is
// where the lobe loses most); render/environment.glsl reads it so. Its NumPy
// twin is render/environment.py's split_sum_table.
#include "ibl/sampling.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(rg16f, binding = 0) writeonly uniform image2D u_target;
uniform int u_size;
uniform int u_samples;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (texel.x >= u_size || texel.y >= u_size) {
        return;
    }
    float n_dot_v = max(float(texel.x) / float(u_size - 1), 1e-3);
    float roughness = float(texel.y) / float(u_size - 1);
    float alpha = roughness * roughness;
    vec3 v = vec3(sqrt(1.0 - n_dot_v * n_dot_v), 0.0, n_dot_v);
    mat3 frame = mat3(1.0);
    vec2 sum = vec2(0.0);
    for (int i = 0; i < u_samples; ++i) {
        vec3 h = sample_ggx(hammersley(uint(i), uint(u_samples)), alpha, frame);
        float v_dot_h = dot(v, h);
        vec3 l = 2.0 * v_dot_h * h - v;
        float n_dot_l = l.z;
        if (n_dot_l <= 0.0 || v_dot_h <= 0.0) {
            continue;
        }
        // D V (n.l) over the sample density D (n.h) / (4 v.h)
        float g = 4.0 * v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha) * v_dot_h * n_dot_l / h.z;
        float fc = pow(1.0 - v_dot_h, 5.0);
        sum += vec2(g * (1.0 - fc), g * fc);
    }
    imageStore(u_target, texel, vec4(sum / float(u_samples), 0.0, 0.0));
}
