#version 410 core
// Each tessellated vertex of each patch, evaluated, as a point on its own
// pixel of a float target: patch k's vertex at grid (i, j) of a level-L
// tessellation is element k (L + 1)^2 + j (L + 1) + i, rows of u_size.x.
#include "subdivision/patch.glsl"
layout(quads, equal_spacing, ccw, point_mode) in;
in vec4 tcs_point[];
out vec3 tes_position;
out vec3 tes_normal;
uniform float u_level;
uniform ivec2 u_size;

void main() {
    vec4 points[PATCH_POINTS];
    for (int k = 0; k < PATCH_POINTS; ++k) {
        points[k] = tcs_point[k];
    }
    vec4 p, p_u, p_v;
    evaluate_patch(points, gl_TessCoord.xy, p, p_u, p_v);
    tes_position = p.xyz;
    vec3 n = cross(p_u.xyz, p_v.xyz);
    tes_normal = n / max(length(n), 1e-30);
    int side = int(u_level) + 1;
    ivec2 grid = ivec2(round(gl_TessCoord.xy * u_level));
    int element = gl_PrimitiveID * side * side + grid.y * side + grid.x;
    vec2 pixel = vec2(element % u_size.x, element / u_size.x) + 0.5;
    gl_Position = vec4(pixel / vec2(u_size) * 2.0 - 1.0, 0.0, 1.0);
    gl_PointSize = 1.0;
}
