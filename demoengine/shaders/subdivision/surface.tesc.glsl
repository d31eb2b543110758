#version 430 core
// Each patch's tessellation levels from this frame's PatchLevels: its
// sides' (every patch along a side reads the same number) and its insides';
// a patch whose control hull (which holds the patch: B-spline, Bezier and
// Gregory nets all do) lies wholly outside one plane of the pass's frustum
// gets level 0, which drops it; so does an undisplaced B-spline patch facing
// wholly away from the eye in the colour passes of one-sided surfaces (its normals
// p_u x p_v are positive blends of its net's u- and v-differences' cross
// products, bounded by a cone, and every hull point sees the cone's back).
layout(vertices = 1) out;
#include "render/frame.glsl"
#include "render/instances.glsl"
#include "subdivision/tessellated.glsl"

in int vs_patch[];
patch out int tcs_patch;
uniform float u_displacement_bound;  // how far displacement may move the surface off its hull (object units)

bool hull_outside_frustum(int patch_index) {
    mat4 to_clip = u_view_projection * INSTANCE.model;
    int base = patch_point_base(patch_index);
    int count = patch_point_count(patch_index);
    // The hull's box, grown by the displacement, tested corner by corner against each plane.
    vec3 low = patch_points[base].xyz, high = low;
    for (int k = 1; k < count; ++k) {
        low = min(low, patch_points[base + k].xyz);
        high = max(high, patch_points[base + k].xyz);
    }
    low -= u_displacement_bound;
    high += u_displacement_bound;
    bvec3 below = bvec3(true), above = bvec3(true);
    for (int c = 0; c < 8; ++c) {
        vec3 corner = vec3((c & 1) != 0 ? high.x : low.x, (c & 2) != 0 ? high.y : low.y,
                           (c & 4) != 0 ? high.z : low.z);
        vec4 clip = to_clip * vec4(corner, 1.0);
        below = bvec3(below.x && clip.x < -clip.w, below.y && clip.y < -clip.w, below.z && clip.z < -clip.w);
        above = bvec3(above.x && clip.x > clip.w, above.y && clip.y > clip.w, above.z && clip.z > clip.w);
    }
    return any(below) || any(above);
}

#if !defined(PASS_DEPTH) && !defined(PASS_CAPTURE) && !defined(DOUBLE_SIDED)
bool hull_faces_away(int patch_index) {
    if (patch_index >= u_regular_patches || u_displacement_bound > 0.0) {
        return false;  // an end cap's normals are not bounded by its points' differences; displaced ones tilt
    }
    int base = patch_index * 16;
    vec3 net[16];
    for (int k = 0; k < 16; ++k) {
        net[k] = patch_points[base + k].xyz;
    }
    vec3 cones[144];
    vec3 axis = vec3(0.0);
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 3; ++i) {
            vec3 along_u = net[j * 4 + i + 1] - net[j * 4 + i];
            for (int m = 0; m < 3; ++m) {
                for (int n = 0; n < 4; ++n) {
                    vec3 c = cross(along_u, net[(m + 1) * 4 + n] - net[m * 4 + n]);
                    float size = length(c);
                    c = size > 0.0 ? c / size : c;
                    cones[(j * 3 + i) * 12 + m * 4 + n] = c;
                    axis += c;
                }
            }
        }
    }
    float size = length(axis);
    if (size <= 0.0) {
        return false;
    }
    axis /= size;
    float widest = 1.0;  // cos of the cone's half angle
    for (int k = 0; k < 144; ++k) {
        widest = min(widest, dot(axis, cones[k]));
    }
    if (widest <= 0.0) {
        return false;  // wider than a hemisphere: some normal may face any eye
    }
    float margin = sqrt(1.0 - widest * widest);  // sin of the half angle
    vec4 eye = inverse(INSTANCE.model) * pass_eye();
    for (int k = 0; k < 16; ++k) {
        vec3 to_eye = (eye.xyz - eye.w * net[k]) * (eye.w < 0.0 ? -1.0 : 1.0);
        if (dot(axis, to_eye) >= -margin * length(to_eye)) {
            return false;
        }
    }
    return true;
}
#endif

void main() {
    int patch_index = vs_patch[0];
    tcs_patch = patch_index;
    int base = 6 * patch_index;
    float s0 = float(patch_levels[base]), s1 = float(patch_levels[base + 1]);
    float s2 = float(patch_levels[base + 2]), s3 = float(patch_levels[base + 3]);
#ifdef PASS_CAPTURE
    bool culled = false;
#else
    bool culled = hull_outside_frustum(patch_index);
#endif
#if !defined(PASS_DEPTH) && !defined(PASS_CAPTURE) && !defined(DOUBLE_SIDED)
    culled = culled || hull_faces_away(patch_index);
#endif
    // GL's outer levels: 0 the u = 0 side (our side 3), 1 v = 0 (side 0), 2 u = 1 (side 1), 3 v = 1 (side 2).
    gl_TessLevelOuter[0] = culled ? 0.0 : s3;
    gl_TessLevelOuter[1] = culled ? 0.0 : s0;
    gl_TessLevelOuter[2] = culled ? 0.0 : s1;
    gl_TessLevelOuter[3] = culled ? 0.0 : s2;
    gl_TessLevelInner[0] = float(patch_levels[base + 4]);
    gl_TessLevelInner[1] = float(patch_levels[base + 5]);
}
