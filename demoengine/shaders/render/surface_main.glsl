#pragma once
// main() of every surface's fragment stage, after the surface's code: the
// alpha mode first (MASK discards in every pass, so a cut-out casts the
// shadow of its opaque texels only), then, in the colour pass, the surface
// lit and pre-exposed (the frame's exposure applied here, so an LDR target
// needs no separate pass).
#include "render/frame.glsl"

layout(location = 0) out vec4 frag_color;

void main() {
    float coverage = surface_alpha(surface_prepare());
#ifndef PASS_DEPTH
    frag_color = vec4(surface_shade() * u_camera.w, coverage);
#endif
}
