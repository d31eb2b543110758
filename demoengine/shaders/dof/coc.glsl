#pragma once
// The circle of confusion from a depth-buffer value: coc = |depth * scale + bias|
// (the thin lens, linear in the depth buffer's value), as a fraction of the
// image height, clamped; and as uv extents (uv runs over the width in x).
uniform sampler2D u_depth;
uniform vec2 u_coc;          // scale, bias (fractions of the image height)
uniform float u_max_coc;     // largest diameter, a fraction of the image height
uniform float u_aspect;      // width / height

float signed_coc(float depth) {
    return clamp(depth * u_coc.x + u_coc.y, -u_max_coc, u_max_coc);
}

float coc_at(vec2 uv) {
    return abs(signed_coc(texture(u_depth, uv).r));
}

vec2 coc_extent(float coc) {
    return vec2(coc / u_aspect, coc);
}
