#version 410 core
// The capture pass: each deformed vertex's world position, normal and
// tangent, as the vertex stage of every other pass computes them, into
// three float attachments (one pixel a vertex).
#include "render/varyings.glsl"

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;
layout(location = 2) out vec4 out_tangent;

void main() {
    out_position = vec4(v_world, 1.0);
#ifdef HAS_NORMAL
    out_normal = vec4(normalize(v_normal), 0.0);
#else
    out_normal = vec4(0.0);
#endif
#ifdef HAS_TANGENT
    out_tangent = vec4(normalize(v_tangent.xyz), v_tangent.w);
#else
    out_tangent = vec4(0.0);
#endif
}
