#version 430 core
// A skinned cage's control values posed on the GPU, as the vertex stage skins a mesh (linear blend:
// each vertex by the weighted sum of its joints' matrices, in the node's space); the carried value
// in w (baked occlusion) goes through. render/patch_compute.py runs it; the CPU's twin is
// geometry/deform.py's skin.
layout(local_size_x = 64) in;

#ifndef INFLUENCE_SETS
#define INFLUENCE_SETS 1  // four joints a vertex each (JOINTS_0/WEIGHTS_0, then JOINTS_1/WEIGHTS_1)
#endif

struct Influence {
    ivec4 joints;
    vec4 weights;
};

layout(std430, binding = 0) writeonly buffer ControlValues { vec4 control_values[]; };
layout(std430, binding = 1) readonly buffer RestValues { vec4 rest_values[]; };
layout(std430, binding = 2) readonly buffer Influences { Influence influences[]; };  // INFLUENCE_SETS a vertex
layout(std430, binding = 3) readonly buffer JointRows { vec4 joint_rows[]; };  // each joint's top three rows

uniform int u_vertices;

void main() {
    int vertex = int(gl_GlobalInvocationID.x);
    if (vertex >= u_vertices) {
        return;
    }
    vec4 rows[3] = vec4[3](vec4(0.0), vec4(0.0), vec4(0.0));
    for (int set = 0; set < INFLUENCE_SETS; ++set) {
        Influence influence = influences[vertex * INFLUENCE_SETS + set];
        for (int k = 0; k < 4; ++k) {
            int joint = influence.joints[k];
            float weight = influence.weights[k];
            for (int r = 0; r < 3; ++r) {
                rows[r] += weight * joint_rows[3 * joint + r];
            }
        }
    }
    vec4 rest = vec4(rest_values[vertex].xyz, 1.0);
    control_values[vertex] = vec4(dot(rows[0], rest), dot(rows[1], rest), dot(rows[2], rest), rest_values[vertex].w);
}
