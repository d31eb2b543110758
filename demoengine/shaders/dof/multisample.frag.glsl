#version 410 core
// The simple technique's fetch split into several smaller ones spread over
// the circle of confusion, to hide bilinear magnification of the coarse mip
// levels: a rotated grid of 4 (5 with the centre), or N Poisson taps turned
// by a per-pixel angle.
#include "dof/coc.glsl"
#include "lib/noise.glsl"
#include "lib/poisson.glsl"

uniform sampler2D u_color;
uniform int u_samples;
uniform int u_rotated_grid;   // 1: the rotated grid, 0: jittered Poisson taps

in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

const vec2 ROTATED_GRID[4] = vec2[](vec2(-0.125, -0.375), vec2(0.375, -0.125), vec2(0.125, 0.375),
                                    vec2(-0.375, 0.125));

void main() {
    float coc = coc_at(v_uv);
    vec2 extent = coc_extent(coc);
    vec4 sum = vec4(0.0);
    if (u_rotated_grid == 1) {
        int taps = clamp(u_samples, 4, 5);
        vec2 footprint = extent * 0.5;
        for (int i = 0; i < 4; ++i) {
            sum += textureGrad(u_color, v_uv + ROTATED_GRID[i] * extent, vec2(footprint.x, 0.0), vec2(0.0, footprint.y));
        }
        if (taps == 5) {
            sum += textureGrad(u_color, v_uv, vec2(footprint.x, 0.0), vec2(0.0, footprint.y));
        }
        frag_color = sum / float(taps);
        return;
    }
    int taps = clamp(u_samples, 1, 16);
    vec2 footprint = extent / sqrt(float(taps));
    float angle = 6.28318530718 * interleaved_gradient_noise(gl_FragCoord.xy);
    mat2 spin = mat2(cos(angle), sin(angle), -sin(angle), cos(angle));
    for (int i = 0; i < 16; ++i) {
        if (i >= taps) {
            break;
        }
        vec2 offset = spin * POISSON_DISC[i] * 0.5;   // the disc's radius is half the diameter
        sum += textureGrad(u_color, v_uv + offset * extent, vec2(footprint.x, 0.0), vec2(0.0, footprint.y));
    }
    frag_color = sum / float(taps);
}
