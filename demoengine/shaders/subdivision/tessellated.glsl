#pragma once
// A patch table drawn as one draw of single-vertex patches, each vertex
// the index of its patch (subdivision/surface.vert.glsl): its points, the tessellation's tables and this
// frame's side levels are storage buffers (render/tessellation.py fills
// them from geometry/subdivision/tessellation.py, which says why this is
// crack-free). Regular patches come first (u_regular_patches of them, 16
// points each), then end caps (END_CAP_POINTS each: 20 Gregory, 16
// B-spline or 4 bilinear).
#include "subdivision/patch.glsl"

#ifndef END_CAP_POINTS
#define END_CAP_POINTS 20
#endif

layout(std430, binding = 0) readonly buffer PatchPoints { vec4 patch_points[]; };
// Per side (4 a patch): its first piece, its second or -1, whether it runs against them.
layout(std430, binding = 1) readonly buffer PatchSides { ivec4 patch_sides[]; };
// Per piece: the owner side, whether the owner runs against it, the owners of its start and end points.
layout(std430, binding = 2) readonly buffer PatchPieces { ivec4 patch_pieces[]; };
// This frame's segments, six a patch: its sides 0 to 3, then its inside along u and along v.
layout(std430, binding = 3) readonly buffer PatchLevels { int patch_levels[]; };

int side_level(int side) {
    return patch_levels[6 * (side / 4) + side % 4];
}
// Each patch's four corners' texture coordinates (face-varying, bilinear inside).
layout(std430, binding = 4) readonly buffer PatchTexcoords { vec2 patch_texcoords[]; };
// Each patch's four corners' colours (face-varying: each patch its own face's), when the surface has them.
layout(std430, binding = 5) readonly buffer PatchColors { vec4 patch_colors[]; };

uniform int u_regular_patches;

const vec2 PATCH_CORNERS[4] = vec2[4](vec2(0.0, 0.0), vec2(1.0, 0.0), vec2(1.0, 1.0), vec2(0.0, 1.0));

int patch_point_base(int patch_index) {
    return patch_index < u_regular_patches ? patch_index * 16
                                     : u_regular_patches * 16 + (patch_index - u_regular_patches) * END_CAP_POINTS;
}

int patch_point_count(int patch_index) {
    return patch_index < u_regular_patches ? 16 : END_CAP_POINTS;
}

// Patch ``patch_index`` (either kind) at (u, v).
void evaluate_at(int patch_index, vec2 uv, out vec4 p, out vec4 p_u, out vec4 p_v) {
    int base = patch_point_base(patch_index);
    if (patch_index < u_regular_patches) {
        vec4 net[16];
        for (int k = 0; k < 16; ++k) {
            net[k] = patch_points[base + k];
        }
        evaluate_bspline(net, uv, p, p_u, p_v);
        return;
    }
    vec4 points[END_CAP_POINTS];
    for (int k = 0; k < END_CAP_POINTS; ++k) {
        points[k] = patch_points[base + k];
    }
#if END_CAP_POINTS == 4
    evaluate_bilinear(points, uv, p, p_u, p_v);
#elif END_CAP_POINTS == 20
    evaluate_gregory(points, uv, p, p_u, p_v);
#else
    evaluate_bspline(points, uv, p, p_u, p_v);
#endif
}

// The point ``step`` of ``level`` along side k of a patch (run from its corner k), from integers alone.
vec2 side_point(int k, int step, int level) {
    float t = float(step) / float(level);
    float back = float(level - step) / float(level);
    return k == 0 ? vec2(t, 0.0) : k == 1 ? vec2(1.0, t) : k == 2 ? vec2(back, 1.0) : vec2(0.0, back);
}

// The side a tessellated vertex lies on (-1 inside; corners go to the first side that reaches them).
int vertex_side(vec2 coord) {
    return coord.y == 0.0 ? 0 : coord.x == 1.0 ? 1 : coord.y == 1.0 ? 2 : coord.x == 0.0 ? 3 : -1;
}

// Its step along that side, from the side's corner.
int vertex_step(vec2 coord, int k, int level) {
    int along_u = int(round(coord.x * float(level)));
    int along_v = int(round(coord.y * float(level)));
    return k == 0 ? along_u : k == 1 ? along_v : k == 2 ? level - along_u : level - along_v;
}

// Where the vertex at ``coord`` of ``patch`` is evaluated: inside, there; on a side, by the
// owner of the piece or point it falls on, at the owner's own parameters.
void vertex_owner(int patch_index, vec2 coord, out int owner, out vec2 uv) {
    owner = patch_index;
    uv = coord;
    int k = vertex_side(coord);
    if (k < 0) {
        return;
    }
    int side = 4 * patch_index + k;
    int level = side_level(side);
    int steps = vertex_step(coord, k, level);
    ivec4 info = patch_sides[side];
    int count = info.y >= 0 ? 2 : 1;
    int factor = level / count;
    int which = min(steps / factor, count - 1);
    int step = steps - which * factor;
    ivec4 piece = patch_pieces[which == 0 ? info.x : info.y];
    bool against = info.z != 0;
    int point = step == 0 ? (against ? piece.w : piece.z) : step == factor ? (against ? piece.z : piece.w) : -1;
    if (point >= 0) {
        owner = point / 4;
        uv = PATCH_CORNERS[point % 4];
        return;
    }
    int along = against ? factor - step : step;
    owner = piece.x / 4;
    uv = side_point(piece.x % 4, piece.y != 0 ? factor - along : along, factor);
}

vec4 patch_color(int patch_index, vec2 uv) {
    int base = 4 * patch_index;
    return mix(mix(patch_colors[base], patch_colors[base + 1], uv.x),
               mix(patch_colors[base + 3], patch_colors[base + 2], uv.x), uv.y);
}

vec2 patch_texcoord(int patch_index, vec2 uv) {
    int base = 4 * patch_index;
    return mix(mix(patch_texcoords[base], patch_texcoords[base + 1], uv.x),
               mix(patch_texcoords[base + 3], patch_texcoords[base + 2], uv.x), uv.y);
}
