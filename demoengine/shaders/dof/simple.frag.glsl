#version 410 core
// Depth of field as the Toys demo did it: one fetch from the colour's mip
// chain, the level chosen by the circle of confusion through textureGrad.
// PREMULTIPLIED: the source is a depth layer with coverage in alpha, and
// pixels with nothing in the layer blur as much as the layer's edge
// (u_empty_coc), so a near layer's blur spreads over what lies behind it.
// SHOW_COC: write the circle of confusion instead, for checking it.
#include "dof/coc.glsl"

uniform sampler2D u_color;
uniform float u_empty_coc;

in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

void main() {
    float depth = texture(u_depth, v_uv).r;
    float coc = abs(signed_coc(depth));
#ifdef PREMULTIPLIED
    if (depth >= 1.0) {
        coc = u_empty_coc;
    }
#endif
#ifdef SHOW_COC
    frag_color = vec4(coc, signed_coc(depth), depth, 1.0);
#else
    vec2 extent = coc_extent(coc);
    frag_color = textureGrad(u_color, v_uv, vec2(extent.x, 0.0), vec2(0.0, extent.y));
#endif
}
