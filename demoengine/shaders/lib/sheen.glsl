#pragma once
// KHR_materials_sheen's lobe (render/sheen.py is its NumPy twin and makes the
// albedo table): Estevez and Kulla's Charlie distribution and their fitted
// visibility, as the glTF Sample Viewer has them, at a sheen roughness
// clamped to [MIN_SHEEN_ROUGHNESS, 1].
#include "lib/brdf.glsl"

const float MIN_SHEEN_ROUGHNESS = 0.07;
uniform sampler2D u_sheen_albedo;  // E(n.v, roughness): the lobe's directional albedo

float d_charlie(float n_dot_h, float roughness) {
    float inverse = 1.0 / (roughness * roughness);
    float sine_squared = max(1.0 - n_dot_h * n_dot_h, 0.0);
    return (2.0 + inverse) * pow(sine_squared, inverse * 0.5) / (2.0 * PI);
}

float sheen_lambda_fit(float x, float alpha) {
    float t = (1.0 - alpha) * (1.0 - alpha);
    float a = mix(21.5473, 25.3245, t), b = mix(3.82987, 3.32435, t), c = mix(0.19823, 0.16801, t);
    float d = mix(-1.97760, -1.27393, t), e = mix(-4.32054, -4.85967, t);
    return a / (1.0 + b * pow(x, c)) + d * x + e;
}

float sheen_lambda(float cosine, float alpha) {
    cosine = abs(cosine);
    return cosine < 0.5 ? exp(sheen_lambda_fit(cosine, alpha))
                        : exp(2.0 * sheen_lambda_fit(0.5, alpha) - sheen_lambda_fit(1.0 - cosine, alpha));
}

float v_sheen(float n_dot_l, float n_dot_v, float roughness) {
    float alpha = roughness * roughness;
    float denominator = (1.0 + sheen_lambda(n_dot_v, alpha) + sheen_lambda(n_dot_l, alpha)) * (4.0 * n_dot_v * n_dot_l);
    return clamp(1.0 / max(denominator, 1e-12), 0.0, 1.0);
}

float sheen_albedo(float n_dot_v, float roughness) {
    float size = float(textureSize(u_sheen_albedo, 0).x);
    return texture(u_sheen_albedo, (vec2(n_dot_v, roughness) * (size - 1.0) + 0.5) / size).r;
}
