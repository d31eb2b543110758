#version 410 core
// Gather depth of field, first pass: the colour and the signed radius of the
// circle of confusion in pixels (negative in front of the focus plane). The
// signed radius grows with depth, so later passes also order taps by it.
#include "dof/coc.glsl"

uniform sampler2D u_color;
uniform float u_pixels;   // pixels per image height

in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

void main() {
    frag_color = vec4(texture(u_color, v_uv).rgb, 0.5 * signed_coc(texture(u_depth, v_uv).r) * u_pixels);
}
