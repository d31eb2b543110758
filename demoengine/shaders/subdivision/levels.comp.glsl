#version 430 core
// This frame's tessellation levels on the GPU: TessellationTable.levels (geometry/subdivision/
// tessellation.py, which gives the rules and why they stay crack-free) in four steps that
// render/patch_compute.py dispatches in turn (LEVELS_STEP):
//   1, a piece each: its length on screen and its chords' error, from its samples at thirds of its
//      owner's side;
//   2, a patch each: its inside's level from its net's second differences (with a maximum error),
//      raised on the pieces of its sides;
//   3, a piece each: capped at its most segments, the pieces under one transition side tied;
//   4, a patch each: its six levels as the tessellation stages read them, and its triangles counted.
layout(local_size_x = 64) in;

#ifndef END_CAP_POINTS
#define END_CAP_POINTS 20
#endif
#define MAX_LEVEL 64

// The patch points, then (from u_point_rows on) the same less their patch's origin; the pieces' samples,
// 4 rows of Q (t = 0, 1/3, 2/3, 1), then the same less their piece's origin (stencils.comp.glsl): the
// differences are taken between the latter, so float32 keeps their digits.
layout(std430, binding = 0) readonly buffer PatchPoints { vec4 patch_points[]; };
layout(std430, binding = 1) readonly buffer PatchSides { ivec4 patch_sides[]; };
layout(std430, binding = 2) readonly buffer PieceSamples { vec4 piece_samples[]; };
// Per piece: (the segments it wants, its group's shared segments) and (its group, its most segments).
layout(std430, binding = 3) buffer PieceLevels { ivec2 piece_levels[]; };
layout(std430, binding = 4) readonly buffer PieceTies { ivec2 piece_ties[]; };
layout(std430, binding = 5) buffer PatchLevels { int patch_levels[]; };  // six a patch; step 2 leaves the inside in [4]
layout(std430, binding = 6) buffer TriangleCount { uint triangle_count; };

uniform int u_pieces;
uniform int u_patches;
uniform int u_regular_patches;
uniform int u_point_rows;
uniform mat4 u_model;
uniform vec4 u_model_depth_row;  // the view-projection's last row through the model: w of a control point
uniform float u_pixels_per_unit;
uniform float u_pixels_per_segment;
uniform float u_max_error;       // 0: none
uniform float u_stretch;         // the model's largest stretch

#if LEVELS_STEP == 1
void main() {
    int piece = int(gl_GlobalInvocationID.x);
    if (piece >= u_pieces) {
        return;
    }
    vec3 s[4];  // in the world, less the piece's origin
    float w = 3.4e38;
    for (int k = 0; k < 4; ++k) {
        int row = k * u_pieces + piece;
        s[k] = mat3(u_model) * piece_samples[4 * u_pieces + row].xyz;
        w = min(w, dot(u_model_depth_row.xyz, piece_samples[row].xyz) + u_model_depth_row.w);
    }
    float scale = u_pixels_per_unit / max(w, 1e-6);
    float on_screen = (distance(s[1], s[0]) + distance(s[2], s[1]) + distance(s[3], s[2])) * scale;
    float wanted = ceil(on_screen / u_pixels_per_segment);
    if (u_max_error > 0.0) {  // the Bezier points through the four samples, and n chords' largest error
        vec3 p1 = (-5.0 * s[0] + 18.0 * s[1] - 9.0 * s[2] + 2.0 * s[3]) / 6.0;
        vec3 p2 = (2.0 * s[0] - 9.0 * s[1] + 18.0 * s[2] - 5.0 * s[3]) / 6.0;
        float second = max(length(s[0] - 2.0 * p1 + p2), length(p1 - 2.0 * p2 + s[3]));
        wanted = max(wanted, ceil(sqrt(0.75 * second * scale / u_max_error)));
    }
    piece_levels[piece] = ivec2(int(clamp(wanted, 1.0, float(MAX_LEVEL))), 0);
    if (piece == 0) {
        triangle_count = 0u;
    }
}
#elif LEVELS_STEP == 2
// A patch's 4 x 4 net (rows along v) from its points from ``first`` on (end caps: a Gregory patch's
// Bezier net at its centre, in gregory.py's order; a bilinear patch's 4 corners); how many points it has.
int patch_net(int patch_index, int first, out vec3 net[16]) {
    bool regular = patch_index < u_regular_patches;
    int base = first + (regular ? patch_index * 16
                                : u_regular_patches * 16 + (patch_index - u_regular_patches) * END_CAP_POINTS);
    if (regular || END_CAP_POINTS == 16) {
        for (int k = 0; k < 16; ++k) {
            net[k] = patch_points[base + k].xyz;
        }
        return 16;
    }
    if (END_CAP_POINTS == 4) {
        for (int k = 0; k < 4; ++k) {
            net[k] = patch_points[base + k].xyz;
        }
        return 4;
    }
    const int corners[16] = int[16](0, 1, 7, 5, 2, -1, -1, 6, 16, -1, -1, 12, 15, 17, 11, 10);
    for (int k = 0; k < 16; ++k) {
        net[k] = corners[k] >= 0 ? patch_points[base + corners[k]].xyz : vec3(0.0);
    }
    net[5] = 0.5 * patch_points[base + 3].xyz + 0.5 * patch_points[base + 4].xyz;
    net[6] = 0.5 * patch_points[base + 8].xyz + 0.5 * patch_points[base + 9].xyz;
    net[10] = 0.5 * patch_points[base + 13].xyz + 0.5 * patch_points[base + 14].xyz;
    net[9] = 0.5 * patch_points[base + 18].xyz + 0.5 * patch_points[base + 19].xyz;
    return 16;
}

// The largest of a net's second differences: along u, along v, and mixed (rows along v).
void second_differences(vec3 net[16], out float uu, out float vv, out float uv) {
    uu = vv = uv = 0.0;
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 2; ++i) {
            vec3 a = net[j * 4 + i + 2] - 2.0 * net[j * 4 + i + 1] + net[j * 4 + i];
            vec3 b = net[(i + 2) * 4 + j] - 2.0 * net[(i + 1) * 4 + j] + net[i * 4 + j];
            uu = max(uu, dot(a, a));
            vv = max(vv, dot(b, b));
        }
    }
    for (int j = 0; j < 3; ++j) {
        for (int i = 0; i < 3; ++i) {
            vec3 c = net[(j + 1) * 4 + i + 1] - net[(j + 1) * 4 + i] - net[j * 4 + i + 1] + net[j * 4 + i];
            uv = max(uv, dot(c, c));
        }
    }
    uu = sqrt(uu);
    vv = sqrt(vv);
    uv = sqrt(uv);
}

void main() {
    int patch_index = int(gl_GlobalInvocationID.x);
    if (patch_index >= u_patches) {
        return;
    }
    int interior = 1;
    if (u_max_error > 0.0) {
        vec3 net[16];
        int count = patch_net(patch_index, u_point_rows, net);  // less the patch's origin: the differences
        float bound;
        if (count == 4) {  // bilinear: only the twist
            bound = 2.0 * length(net[0] - net[1] + net[2] - net[3]);
        } else {  // a Gregory net's derivatives are a cubic Bezier's: 6 (9 mixed) times its differences
            bool bezier = patch_index >= u_regular_patches && END_CAP_POINTS == 20;
            float uu, vv, uv;
            second_differences(net, uu, vv, uv);
            bound = (bezier ? 6.0 : 1.0) * (uu + vv) + 2.0 * (bezier ? 9.0 : 1.0) * uv;
        }
        patch_net(patch_index, 0, net);  // where it is: the nearest depth
        float nearest = 3.4e38;
        for (int k = 0; k < count; ++k) {
            nearest = min(nearest, dot(u_model_depth_row.xyz, net[k]) + u_model_depth_row.w);
        }
        float across = ceil(sqrt(bound * u_stretch * u_pixels_per_unit / max(nearest, 1e-6) / (8.0 * u_max_error)));
        interior = int(clamp(across, 1.0, float(MAX_LEVEL)));
        for (int k = 0; k < 4; ++k) {  // the sides take the inside's level too (a transition's pieces half each)
            ivec4 side = patch_sides[4 * patch_index + k];
            int pieces = side.y >= 0 ? 2 : 1;
            int need = (interior + pieces - 1) / pieces;
            atomicMax(piece_levels[side.x].x, need);
            if (side.y >= 0) {
                atomicMax(piece_levels[side.y].x, need);
            }
        }
    }
    patch_levels[6 * patch_index + 4] = interior;
}
#elif LEVELS_STEP == 3
void main() {
    int piece = int(gl_GlobalInvocationID.x);
    if (piece >= u_pieces) {
        return;
    }
    ivec2 ties = piece_ties[piece];
    atomicMax(piece_levels[ties.x].y, min(piece_levels[piece].x, ties.y));
}
#elif LEVELS_STEP == 4
void main() {
    int patch_index = int(gl_GlobalInvocationID.x);
    if (patch_index >= u_patches) {
        return;
    }
    int interior = patch_levels[6 * patch_index + 4];
    int sides[4];
    for (int k = 0; k < 4; ++k) {
        ivec4 side = patch_sides[4 * patch_index + k];
        sides[k] = piece_levels[piece_ties[side.x].x].y * (side.y >= 0 ? 2 : 1);
        patch_levels[6 * patch_index + k] = sides[k];
    }
    int along_u = max(max(sides[0], sides[2]), interior);
    int along_v = max(max(sides[1], sides[3]), interior);
    patch_levels[6 * patch_index + 4] = along_u;
    patch_levels[6 * patch_index + 5] = along_v;
    // GL's quad tessellator (TessellationTable.gpu_triangles): inside (u - 2)(v - 2) quads, a strip a side.
    bool single = along_u == 1 && along_v == 1 && sides[0] == 1 && sides[1] == 1 && sides[2] == 1 && sides[3] == 1;
    int u = max(along_u, 2), v = max(along_v, 2);
    int strips = sides[0] + sides[2] + 2 * u + sides[1] + sides[3] + 2 * v - 8;
    atomicAdd(triangle_count, uint(single ? 2 : 2 * (u - 2) * (v - 2) + strips));
}
#endif
