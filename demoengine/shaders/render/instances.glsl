#pragma once
// The instances of one draw: a range of the pass's instance buffer. Each carries its model matrix, its normal matrix (made
// on the CPU, once per moved node) and INSTANCE_SLOTS vec4s of per-instance
// surface parameters (render/layout.py packs them). INSTANCE_CAPACITY is
// how many fit the device's largest uniform block, at most 1024.
#ifndef INSTANCE_CAPACITY
#define INSTANCE_CAPACITY 256
#endif
#ifndef INSTANCE_SLOTS
#define INSTANCE_SLOTS 0
#endif

struct Instance {
    mat4 model;
    mat3 normal_matrix;
#if INSTANCE_SLOTS > 0
    vec4 params[INSTANCE_SLOTS];
#endif
};

layout(std140) uniform Instances {
    Instance u_instances[INSTANCE_CAPACITY];
};

// This vertex's instance. A batch of one reads element 0: indexing by
// gl_InstanceID costs a per-vertex gather on a software rasterizer.
#ifdef SINGLE_INSTANCE
#define INSTANCE u_instances[0]
#else
#define INSTANCE u_instances[gl_InstanceID]
#endif
