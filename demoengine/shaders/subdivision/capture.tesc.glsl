#version 410 core
// Every patch tessellated u_level times along each edge and inside (capture: a known grid).
layout(vertices = PATCH_POINTS) out;
in vec4 vs_point[];
out vec4 tcs_point[];
uniform float u_level;

void main() {
    tcs_point[gl_InvocationID] = vs_point[gl_InvocationID];
    if (gl_InvocationID == 0) {
        gl_TessLevelOuter[0] = u_level;
        gl_TessLevelOuter[1] = u_level;
        gl_TessLevelOuter[2] = u_level;
        gl_TessLevelOuter[3] = u_level;
        gl_TessLevelInner[0] = u_level;
        gl_TessLevelInner[1] = u_level;
    }
}
