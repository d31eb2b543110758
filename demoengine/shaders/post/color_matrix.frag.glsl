#version 410 core
// A colour matrix on display values: three dot products of the matrix rows
// with (r, g, b, 1), the fourth component carrying the offset.
uniform sampler2D u_color;
uniform vec4 u_rows[3];

in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

void main() {
    vec4 c = vec4(texture(u_color, v_uv).rgb, 1.0);
    vec3 graded = vec3(dot(u_rows[0], c), dot(u_rows[1], c), dot(u_rows[2], c));
    frag_color = vec4(clamp(graded, 0.0, 1.0), 1.0);
}
