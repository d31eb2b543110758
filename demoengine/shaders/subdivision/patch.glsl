#pragma once
// A Catmull-Clark patch evaluated where the tessellator puts a vertex, the
// GPU side of geometry/subdivision/patches.py: regular patches are bicubic
// B-splines over 16 points (4 rows along v of 4 along u); end caps are
// OpenSubdiv's 20-point Gregory patches (gregory.py gives the order), or
// 16-point B-spline fits, or 4-corner bilinear quads. Points are vec4s
// (xyz: position, w: a value interpolated with it, such as baked occlusion);
// each evaluator returns the point and its two derivatives, as the CPU's do.
// evaluate_patch picks one by PATCH_POINTS (16, 20 or 4; GREGORY for the 20).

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
void evaluate_net(vec4 net[16], vec4 wu, vec4 du, vec4 wv, vec4 dv, out vec4 p, out vec4 p_u, out vec4 p_v) {
    p = vec4(0.0);
    p_u = vec4(0.0);
    p_v = vec4(0.0);
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            vec4 c = net[j * 4 + i];
            p += wu[i] * wv[j] * c;
            p_u += du[i] * wv[j] * c;
            p_v += wu[i] * dv[j] * c;
        }
    }
}

void evaluate_bspline(vec4 net[16], vec2 uv, out vec4 p, out vec4 p_u, out vec4 p_v) {
    vec4 wu, du, wv, dv;
    bspline_basis(uv.x, wu, du);
    bspline_basis(uv.y, wv, dv);
    evaluate_net(net, wu, du, wv, dv, p, p_u, p_v);
}

vec4 gregory_blend(vec4 a, vec4 b, float wa, float wb) {
    return (wa * a + wb * b) / max(wa + wb, 1e-12);
}

// The Bezier net of the Gregory points: each interior point blends its corner's two face points.
void evaluate_gregory(vec4 g[20], vec2 uv, out vec4 p, out vec4 p_u, out vec4 p_v) {
    float u = uv.x, v = uv.y;
    vec4 net[16];
    net[0] = g[0];  net[1] = g[1];  net[2] = g[7];  net[3] = g[5];
    net[4] = g[2];  net[7] = g[6];
    net[8] = g[16]; net[11] = g[12];
    net[12] = g[15]; net[13] = g[17]; net[14] = g[11]; net[15] = g[10];
    net[5] = gregory_blend(g[3], g[4], u, v);
    net[6] = gregory_blend(g[8], g[9], v, 1.0 - u);
    net[10] = gregory_blend(g[13], g[14], 1.0 - u, 1.0 - v);
    net[9] = gregory_blend(g[18], g[19], 1.0 - v, u);
    vec4 wu, du, wv, dv;
    bernstein_basis(u, wu, du);
    bernstein_basis(v, wv, dv);
    evaluate_net(net, wu, du, wv, dv, p, p_u, p_v);
}

void evaluate_bilinear(vec4 c[4], vec2 uv, out vec4 p, out vec4 p_u, out vec4 p_v) {
    float u = uv.x, v = uv.y;
    p = mix(mix(c[0], c[1], u), mix(c[3], c[2], u), v);
    p_u = mix(c[1] - c[0], c[2] - c[3], v);
    p_v = mix(c[3] - c[0], c[2] - c[1], u);
}

#ifdef PATCH_POINTS
// The patch's points (PATCH_POINTS of them) at (u, v).
void evaluate_patch(vec4 points[PATCH_POINTS], vec2 uv, out vec4 p, out vec4 p_u, out vec4 p_v) {
#if PATCH_POINTS == 4
    evaluate_bilinear(points, uv, p, p_u, p_v);
#elif defined(GREGORY)
    evaluate_gregory(points, uv, p, p_u, p_v);
#else
    evaluate_bspline(points, uv, p, p_u, p_v);
#endif
}
#endif
