#pragma once
// The deformation every pass runs in object space, before the instance
// transform, so that the shadow pass sees the same surface as the colour
// pass: morph targets first, then skinning, as glTF orders them. Each is
// compiled in by the vertex features of the draw's program variant
// (render/variants.py); a rigid mesh has neither, and passes through.
//
// Morph targets: every target's deltas are layers of u_morph_targets
// (MORPH_LAYERS a target: POSITION, NORMAL, TANGENT as MORPH_<NAME> say),
// one texel a vertex; the Deform block (render/uniforms.py) lists the active ones as (target,
// weight) pairs, so only they cost, one multiply-add each per attribute.
// Skinning: the skin's joints are texels of u_joints from texel u_deform.y
// on (render/deformation.joint_texels). Linear: each joint's matrix as three
// rows; the weighted matrices are summed first and position, normal and
// tangent transformed once ("accumulated matrix"). SKIN_DUAL_QUATERNION:
// each joint's unit dual quaternion (real, dual) and symmetric stretch in
// four texels; the stretches are summed as matrices, the dual quaternions
// turned onto the strongest joint's hemisphere, summed and normalized
// (UsdSkel's dualQuaternion; geometry/deform.py is the NumPy reference).

#if MORPH_TARGETS > 0 || SKIN_INFLUENCES > 0
#include "generated/deform_block.glsl"  // declared in render/uniforms.py; MORPH_PAIRS = MORPH_TARGETS / 2
#endif

#if MORPH_TARGETS > 0
uniform sampler2DArray u_morph_targets;

vec3 morph_delta(int layer) {
    int width = textureSize(u_morph_targets, 0).x;
    return texelFetch(u_morph_targets, ivec3(gl_VertexID % width, gl_VertexID / width, layer), 0).xyz;
}
#endif

#if SKIN_INFLUENCES > 0
uniform sampler2D u_joints;  // JOINT_TEXELS_PER_ROW texels a row
in uvec4 in_joints_0;
in vec4 in_weights_0;
#if SKIN_INFLUENCES > 4
in uvec4 in_joints_1;
in vec4 in_weights_1;
#endif

#ifdef SKIN_DUAL_QUATERNION
const int JOINT_TEXELS = 4;
#else
const int JOINT_TEXELS = 3;
#endif

vec4 joint_texel(uint joint, int k) {
    int texel = u_deform.y + int(joint) * JOINT_TEXELS + k;
    return texelFetch(u_joints, ivec2(texel % JOINT_TEXELS_PER_ROW, texel / JOINT_TEXELS_PER_ROW), 0);
}

#ifdef SKIN_DUAL_QUATERNION
struct Blend { vec4 real; vec4 dual; mat3 stretch; float weight; };

void add_joint(uint joint, float weight, vec4 pivot, inout Blend blend) {
    if (weight == 0.0) return;
    vec4 real = joint_texel(joint, 0), upper = joint_texel(joint, 2), lower = joint_texel(joint, 3);
    blend.stretch += weight * mat3(upper.xyz, vec3(upper.y, upper.w, lower.x), vec3(upper.z, lower.x, lower.y));
    blend.weight += weight;
    float signed_weight = dot(real, pivot) < 0.0 ? -weight : weight;
    blend.real += signed_weight * real;
    blend.dual += signed_weight * joint_texel(joint, 1);
}

void add_joints(uvec4 joints, vec4 weights, vec4 pivot, inout Blend blend) {
    add_joint(joints.x, weights.x, pivot, blend);
    add_joint(joints.y, weights.y, pivot, blend);
    add_joint(joints.z, weights.z, pivot, blend);
    add_joint(joints.w, weights.w, pivot, blend);
}

// The strongest of four influences (the first of equals) and its weight, folded into (best, most).
void strongest(uvec4 joints, vec4 weights, inout uint best, inout float most) {
    for (int k = 0; k < 4; ++k) {
        if (weights[k] > most) { most = weights[k]; best = joints[k]; }
    }
}

vec3 rotate(vec4 q, vec3 v) {
    return v + 2.0 * cross(q.xyz, cross(q.xyz, v) + q.w * v);
}
#else
void add_joint(uint joint, float weight, inout vec4 r0, inout vec4 r1, inout vec4 r2) {
    r0 += weight * joint_texel(joint, 0);
    r1 += weight * joint_texel(joint, 1);
    r2 += weight * joint_texel(joint, 2);
}

void add_joints(uvec4 joints, vec4 weights, inout vec4 r0, inout vec4 r1, inout vec4 r2) {
    add_joint(joints.x, weights.x, r0, r1, r2);
    add_joint(joints.y, weights.y, r0, r1, r2);
    add_joint(joints.z, weights.z, r0, r1, r2);
    add_joint(joints.w, weights.w, r0, r1, r2);
}
#endif

mat3 cofactor(mat3 m) {  // inverse transpose x |determinant|: carries normals through any linear map
    mat3 c = mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]));
    return dot(m[0], c[0]) < 0.0 ? -c : c;
}
#endif

void deform_vertex(inout vec3 position, inout vec3 normal, inout vec4 tangent) {
#if MORPH_TARGETS > 0
    for (int i = 0; i < u_deform.x; ++i) {
        vec4 pair = u_morph[i / 2];
        vec2 entry = (i % 2 == 0) ? pair.xy : pair.zw;
        int first = int(entry.x) * MORPH_LAYERS;
        float weight = entry.y;
#ifdef MORPH_POSITION
        position += weight * morph_delta(first + MORPH_POSITION);
#endif
#ifdef MORPH_NORMAL
        normal += weight * morph_delta(first + MORPH_NORMAL);
#endif
#ifdef MORPH_TANGENT
        tangent.xyz += weight * morph_delta(first + MORPH_TANGENT);
#endif
    }
#endif
#if SKIN_INFLUENCES > 0 && defined(SKIN_DUAL_QUATERNION)
    uint best = in_joints_0.x;
    float most = -1.0;
    strongest(in_joints_0, in_weights_0, best, most);
#if SKIN_INFLUENCES > 4
    strongest(in_joints_1, in_weights_1, best, most);
#endif
    vec4 pivot = joint_texel(best, 0);
    Blend blend = Blend(vec4(0.0), vec4(0.0), mat3(0.0), 0.0);
    add_joints(in_joints_0, in_weights_0, pivot, blend);
#if SKIN_INFLUENCES > 4
    add_joints(in_joints_1, in_weights_1, pivot, blend);
#endif
    float length_real = length(blend.real);
    vec4 real = vec4(0.0, 0.0, 0.0, 1.0), dual = vec4(0.0);
    if (length_real >= 1e-10) {
        real = blend.real / length_real;
        dual = blend.dual / length_real;
        dual -= dot(real, dual) * real;
    }
    vec3 translation = 2.0 * (real.w * dual.xyz - dual.w * real.xyz + cross(real.xyz, dual.xyz));
    mat3 stretch = blend.stretch / (blend.weight != 0.0 ? blend.weight : 1.0);
    position = rotate(real, stretch * position) + translation;
    normal = rotate(real, cofactor(stretch) * normal);
    tangent.xyz = rotate(real, stretch * tangent.xyz);
#elif SKIN_INFLUENCES > 0
    vec4 r0 = vec4(0.0), r1 = vec4(0.0), r2 = vec4(0.0);  // the rows of the summed matrix
    add_joints(in_joints_0, in_weights_0, r0, r1, r2);
#if SKIN_INFLUENCES > 4
    add_joints(in_joints_1, in_weights_1, r0, r1, r2);
#endif
    vec4 p = vec4(position, 1.0);
    position = vec3(dot(r0, p), dot(r1, p), dot(r2, p));
    mat3 linear = transpose(mat3(r0.xyz, r1.xyz, r2.xyz));
    normal = cofactor(linear) * normal;
    tangent.xyz = linear * tangent.xyz;
#endif
}
