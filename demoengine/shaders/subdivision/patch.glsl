#pragma once
// A Catmull-Clark patch evaluated where the tessellator puts a vertex, the
// GPU side of geometry/subdivision/patches.py: regular patches are bicubic
// B-splines over 16 points (4 rows along v of 4 along u); end caps are
// OpenSubdiv's 20-point Gregory patches (gregory.py gives the order), or
// 16-point B-spline fits, or 4-corner bilinear quads. PATCH_POINTS says which
// (16, 20 or 4; GREGORY for the 20). Each returns the position and its two
// derivatives, as the CPU evaluator does.

void bspline_basis(float t, out vec4 w, out vec4 d) {
    float s = 1.0 - t;
    w = vec4(s * s * s, 3.0 * t * t * t - 6.0 * t * t + 4.0, -3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0,
             t * t * t) / 6.0;
    d = vec4(-3.0 * s * s, 9.0 * t * t - 12.0 * t, -9.0 * t * t + 6.0 * t + 3.0, 3.0 * t * t) / 6.0;
}

void bernstein_basis(float t, out vec4 w, out vec4 d) {
    float s = 1.0 - t;
    w = vec4(s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t);
    d = vec4(-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t);
}

// A 4 x 4 net (row j along v, column i along u) under the bases of u and v.
void evaluate_net(vec3 net[16], vec4 wu, vec4 du, vec4 wv, vec4 dv, out vec3 p, out vec3 p_u, out vec3 p_v) {
    p = vec3(0.0);
    p_u = vec3(0.0);
    p_v = vec3(0.0);
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            vec3 c = net[j * 4 + i];
            p += wu[i] * wv[j] * c;
            p_u += du[i] * wv[j] * c;
            p_v += wu[i] * dv[j] * c;
        }
    }
}

vec3 gregory_blend(vec3 a, vec3 b, float wa, float wb) {
    return (wa * a + wb * b) / max(wa + wb, 1e-12);
}

// The patch's points (PATCH_POINTS of them) at (u, v).
void evaluate_patch(vec3 points[PATCH_POINTS], vec2 uv, out vec3 p, out vec3 p_u, out vec3 p_v) {
    float u = uv.x, v = uv.y;
#if PATCH_POINTS == 4
    p = mix(mix(points[0], points[1], u), mix(points[3], points[2], u), v);
    p_u = mix(points[1] - points[0], points[2] - points[3], v);
    p_v = mix(points[3] - points[0], points[2] - points[1], u);
#else
    vec3 net[16];
    vec4 wu, du, wv, dv;
#ifdef GREGORY
    // The Bezier net of the Gregory points: each interior point blends its corner's two face points.
    net[0] = points[0];  net[1] = points[1];  net[2] = points[7];  net[3] = points[5];
    net[4] = points[2];  net[7] = points[6];
    net[8] = points[16]; net[11] = points[12];
    net[12] = points[15]; net[13] = points[17]; net[14] = points[11]; net[15] = points[10];
    net[5] = gregory_blend(points[3], points[4], u, v);
    net[6] = gregory_blend(points[8], points[9], v, 1.0 - u);
    net[10] = gregory_blend(points[13], points[14], 1.0 - u, 1.0 - v);
    net[9] = gregory_blend(points[18], points[19], 1.0 - v, u);
    bernstein_basis(u, wu, du);
    bernstein_basis(v, wv, dv);
#else
    for (int k = 0; k < 16; ++k) {
        net[k] = points[k];
    }
    bspline_basis(u, wu, du);
    bspline_basis(v, wv, dv);
#endif
    evaluate_net(net, wu, du, wv, dv, p, p_u, p_v);
#endif
}
