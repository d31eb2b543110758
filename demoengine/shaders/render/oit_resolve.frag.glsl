#version 410 core
// Weighted blended transparency's resolve (McGuire and Bavoil 2013): the
// weighted mean colour of the layers over what lies behind them, drawn with
// the "alpha" blend so the target keeps revealage of its colour.
uniform sampler2D u_accumulated;   // rgb: sum of weighted premultiplied colour; a: product of (1 - alpha)
uniform sampler2D u_weights;       // r: sum of weighted alpha
in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 accumulated = texelFetch(u_accumulated, texel, 0);
    float revealage = accumulated.a;
    if (revealage >= 1.0) {
        discard;  // nothing transparent here
    }
    float weights = texelFetch(u_weights, texel, 0).r;
    frag_color = vec4(accumulated.rgb / max(weights, 1e-5), 1.0 - revealage);
}
