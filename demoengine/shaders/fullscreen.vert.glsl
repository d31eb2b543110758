#version 410 core
// One triangle that covers the viewport, from gl_VertexID alone:
// vertices (0,0), (2,0), (0,2) in uv, so [0,1]^2 is the visible part.
out vec2 v_uv;

void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    v_uv = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
