#pragma once
// The deformation every pass runs in object space, before the instance
// transform, so that the shadow pass sees the same surface as the colour
// pass. Each deformer is compiled in by the vertex feature of the draw's
// program variant (render/variants.py): MORPH_TARGETS, then SKIN_INFLUENCES.
// A rigid mesh has neither, and its vertex passes through unchanged.
void deform_vertex(inout vec3 position, inout vec3 normal, inout vec4 tangent) {
}
