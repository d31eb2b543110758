#pragma once
// Time Machine's rust interpolation (lookup/aging.py): how far a texel's rust
// has deepened from its two reveal times and the age, either computed
// (smoothstep of the normalized difference) or read from the baked table
// (RUST_TABLE: u_rust_table over (age - light reveal, deep - light reveal),
// its texture coordinates' scale and bias in u_rust_coordinates), so a
// material can run with and without its table.

#ifdef RUST_TABLE
uniform sampler2D u_rust_table;
uniform vec4 u_rust_coordinates;  // (scale, bias) of each variable
uniform vec2 u_rust_range;        // the 8-bit table's decode range
#endif

float rust_depth(float age, float light_reveal, float deep_reveal) {
    float since_light = age - light_reveal;
    float until_deep = deep_reveal - light_reveal;
#ifdef RUST_TABLE
    vec2 uv = vec2(since_light, until_deep) * u_rust_coordinates.xz + u_rust_coordinates.yw;
    return u_rust_range.x + texture(u_rust_table, uv).r * (u_rust_range.y - u_rust_range.x);
#else
    float fraction = clamp(since_light / max(until_deep, 1e-3), 0.0, 1.0);
    return fraction * fraction * (3.0 - 2.0 * fraction);
#endif
}
