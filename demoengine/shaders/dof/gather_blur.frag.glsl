#version 410 core
// Gather depth of field, last pass: scatter as gather. A disc of taps as
// wide as the tile's largest circle; each tap lands on this pixel when its
// own circle reaches it. Taps behind this pixel spread no wider than this
// pixel's circle (a sharp surface is not covered by the blur behind it, and
// does not bleed into it); nearer, blurrier taps form a near field whose
// coverage (the share of their discs' energy landing here) lays them over
// the rest, so blurry foreground spreads over sharp background.
#include "lib/noise.glsl"

uniform sampler2D u_prepared;   // rgb colour, signed radius in pixels (same size as the target)
uniform sampler2D u_tiles;      // largest radius near each tile
uniform int u_samples;

in vec2 v_uv;   // for the tile lookup
layout(location = 0) out vec4 frag_color;

const float GOLDEN_ANGLE = 2.39996323;

void main() {
    ivec2 size = textureSize(u_prepared, 0);
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 centre = texelFetch(u_prepared, pixel, 0);
    float centre_radius = abs(centre.a);
    float reach = texture(u_tiles, v_uv).r;
    float weight = 1.0 / max(centre_radius * centre_radius, 1.0);
    vec3 rest = centre.rgb * weight;
    float rest_weight = weight;
    vec3 near = vec3(0.0);
    float near_weight = 0.0;
    float near_coverage = 0.0;
    if (reach >= 0.5) {
        int taps = clamp(u_samples, 1, 128);
        float tap_area = reach * reach / float(taps);   // each tap stands for this much of the disc (in r^2 units)
        float spin = 6.28318530718 * interleaved_gradient_noise(gl_FragCoord.xy);
        for (int i = 0; i < 128; ++i) {
            if (i >= taps) {
                break;
            }
            // the tap is the texel nearest the spiral point, and its distance is that texel's
            float along = reach * sqrt((float(i) + 0.5) / float(taps));
            float angle = float(i) * GOLDEN_ANGLE + spin;
            ivec2 offset = ivec2(round(vec2(cos(angle), sin(angle)) * along));
            float distance = length(vec2(offset));
            vec4 tap = texelFetch(u_prepared, clamp(pixel + offset, ivec2(0), size - 1), 0);
            float radius = abs(tap.a);
            bool nearer = tap.a < centre.a - 0.5;
            float spread = nearer ? radius : min(radius, centre_radius);
            float covers = clamp(spread - distance + 0.5, 0.0, 1.0);   // +0.5: a tap always covers its own pixel
            float w = covers / max(spread * spread, 1.0);
            if (nearer && radius > centre_radius) {
                near += tap.rgb * w;
                near_weight += w;
                near_coverage += w * tap_area;
            } else {
                rest += tap.rgb * w;
                rest_weight += w;
            }
        }
    }
    vec3 color = rest / rest_weight;
    if (near_weight > 0.0) {
        color = mix(color, near / near_weight, clamp(near_coverage, 0.0, 1.0));
    }
    frag_color = vec4(color, 1.0);
}
