#pragma once
// Time Machine's rust interpolation (lookup/aging.py): how far a texel's rust
// has deepened from its two reveal times and the age, computed (smoothstep
// of the normalized difference) or read from the baked table over
// (age - light reveal, deep reveal - light reveal), whose texture
// coordinates' scale and bias (x, y for the first variable, z, w for the
// second) and 8-bit decode range come with it: a material runs with its
// table or without (the benchmark's permutation).

float rust_depth(float age, float light_reveal, float deep_reveal) {
    float fraction = clamp((age - light_reveal) / max(deep_reveal - light_reveal, 1e-3), 0.0, 1.0);
    return fraction * fraction * (3.0 - 2.0 * fraction);
}

float rust_depth_table(sampler2D table, vec4 coordinates, vec2 decode, float age, float light_reveal,
                       float deep_reveal) {
    vec2 uv = vec2(age - light_reveal, deep_reveal - light_reveal) * coordinates.xz + coordinates.yw;
    return decode.x + texture(table, uv).r * (decode.y - decode.x);
}
