#version 430 core
// A tessellated patch table's vertex stage: each patch is one vertex, and
// its index is the vertex's (gl_VertexID), which the control and evaluation
// stages read the patch's points by. (Not gl_PrimitiveID: Mesa's llvmpipe
// restarts it wherever it splits a large draw.)
out int vs_patch;

void main() {
    vs_patch = gl_VertexID;
}
