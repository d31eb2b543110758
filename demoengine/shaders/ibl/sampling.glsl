#pragma once
// What the image-based lighting bakes share: the direction through a texel
// of a cube face (GL's face orientation, as geometry/cubemap.py's face_directions),
// a low-discrepancy sequence, and importance sampling of GGX and of a
// cosine-power lobe about a direction.
#include "lib/brdf.glsl"

vec3 cube_texel_direction(int face, ivec2 texel, int size) {
    vec2 st = (vec2(texel) + 0.5) / float(size) * 2.0 - 1.0;
    float s = st.x, t = st.y;
    vec3 d;
    if (face == 0) d = vec3(1.0, -t, -s);
    else if (face == 1) d = vec3(-1.0, -t, s);
    else if (face == 2) d = vec3(s, 1.0, t);
    else if (face == 3) d = vec3(s, -1.0, -t);
    else if (face == 4) d = vec3(s, -t, 1.0);
    else d = vec3(-s, -t, -1.0);
    return normalize(d);
}

vec2 hammersley(uint i, uint count) {
    uint bits = bitfieldReverse(i);
    return vec2(float(i) / float(count), float(bits) * 2.3283064365386963e-10);
}

// An orthonormal frame (tangent, bitangent) about unit n.
mat3 frame_about(vec3 n) {
    vec3 up = abs(n.z) < 0.999 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
    vec3 tangent = normalize(cross(up, n));
    return mat3(tangent, cross(n, tangent), n);
}

// A half vector about n drawn with density D_GGX(h) (n.h) (alpha = roughness^2).
vec3 sample_ggx(vec2 xi, float alpha, mat3 frame) {
    float phi = 2.0 * PI * xi.x;
    float cos_theta = sqrt((1.0 - xi.y) / (1.0 + (alpha * alpha - 1.0) * xi.y));
    float sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    return frame * vec3(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

// A direction about n drawn with density (power + 1) / (2 pi) cos^power.
vec3 sample_cosine_power(vec2 xi, float power, mat3 frame) {
    float phi = 2.0 * PI * xi.x;
    float cos_theta = pow(1.0 - xi.y, 1.0 / (power + 1.0));
    float sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    return frame * vec3(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}
