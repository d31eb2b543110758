#pragma once
// Model matrices of the instances of one draw, a range of the frame's
// instance buffer. INSTANCE_CAPACITY comes from the renderer (the device's
// largest uniform block / 64 bytes, at most 1024).
#ifndef INSTANCE_CAPACITY
#define INSTANCE_CAPACITY 256
#endif
layout(std140) uniform Instances {
    mat4 u_models[INSTANCE_CAPACITY];
};

mat4 instance_model() {
    return u_models[gl_InstanceID];
}
