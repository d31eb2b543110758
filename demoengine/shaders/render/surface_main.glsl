#pragma once
// main() of every surface's fragment stage, after the surface's code: the
// alpha mode first (MASK discards in every pass, so a cut-out casts the
// shadow of its opaque texels only), then, in the colour pass, the surface
// lit and pre-exposed (the frame's exposure applied here, so an LDR target
// needs no separate pass). The order-independent pass (PASS_OIT) writes
// weighted blended transparency's two sums instead (McGuire and Bavoil
// 2013): premultiplied colour and coverage times a weight that falls with
// depth, and the coverage that the "weighted" blend multiplies into the
// revealage; render/oit_resolve.frag.glsl divides them out.
#include "render/frame.glsl"

layout(location = 0) out vec4 frag_color;
#ifdef PASS_OIT
layout(location = 1) out vec4 frag_weight;

// McGuire and Bavoil's equation 10, with z the view depth in scene units.
float oit_weight(float z, float alpha) {
    return alpha * clamp(10.0 / (1e-5 + pow(z / 5.0, 2.0) + pow(z / 200.0, 6.0)), 1e-2, 3e3);
}
#endif

void main() {
    float coverage = surface_alpha(surface_prepare());
#ifdef PASS_OIT
    coverage = clamp(coverage, 0.0, 1.0);  // outside [0, 1] the revealage product would grow or turn negative
    vec3 color = surface_shade() * u_camera.w;
    float weight = oit_weight(length(u_camera.xyz - v_world), coverage);
    frag_color = vec4(color * weight, coverage);
    frag_weight = vec4(weight);
#elif !defined(PASS_DEPTH)
    frag_color = vec4(surface_shade() * u_camera.w, coverage);
#endif
}
