#version 410 core
// The last pass: linear HDR colour, scaled by the exposure, clamped and
// encoded to sRGB for an 8-bit target.
#include "lib/color.glsl"

uniform sampler2D u_color;
uniform float u_exposure;

in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

void main() {
    vec4 hdr = texture(u_color, v_uv);
    frag_color = vec4(linear_to_srgb(hdr.rgb * u_exposure), clamp(hdr.a, 0.0, 1.0));
}
