#pragma once
// The instances of one draw: a range of the pass's instance buffer. Each
// carries its model matrix, its normal matrix (made on the CPU, once per
// moved node) and INSTANCE_SLOTS vec4s of per-instance surface parameters
// (render/layout.py packs them). INSTANCE_CAPACITY is how many fit the
// device's largest uniform block, at most 1024. Both are the variant's.
#include "generated/instances_block.glsl"  // declared in render/uniforms.py

// This vertex's instance. A batch of one reads element 0: indexing by
// gl_InstanceID costs a per-vertex gather on a software rasterizer.
#ifdef SINGLE_INSTANCE
#define INSTANCE u_instances[0]
#else
#define INSTANCE u_instances[gl_InstanceID]
#endif

// How much a model matrix stretches lengths along each of the model's own axes.
vec3 model_scale(mat4 model) {
    return vec3(length(model[0].xyz), length(model[1].xyz), length(model[2].xyz));
}
