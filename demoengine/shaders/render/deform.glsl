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
// Skinning: each joint's matrix is three rows (texels) of u_joints, the
// frame's joints from u_deform.y on; the weighted matrices are summed first
// and position, normal and tangent transformed once ("accumulated matrix").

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

void add_joint(uint joint, float weight, inout vec4 r0, inout vec4 r1, inout vec4 r2) {
    int texel = (u_deform.y + int(joint)) * 3;
    ivec2 at = ivec2(texel % JOINT_TEXELS_PER_ROW, texel / JOINT_TEXELS_PER_ROW);
    r0 += weight * texelFetch(u_joints, at, 0);
    r1 += weight * texelFetch(u_joints, at + ivec2(1, 0), 0);
    r2 += weight * texelFetch(u_joints, at + ivec2(2, 0), 0);
}

void add_joints(uvec4 joints, vec4 weights, inout vec4 r0, inout vec4 r1, inout vec4 r2) {
    add_joint(joints.x, weights.x, r0, r1, r2);
    add_joint(joints.y, weights.y, r0, r1, r2);
    add_joint(joints.z, weights.z, r0, r1, r2);
    add_joint(joints.w, weights.w, r0, r1, r2);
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
#if SKIN_INFLUENCES > 0
    vec4 r0 = vec4(0.0), r1 = vec4(0.0), r2 = vec4(0.0);  // the rows of the summed matrix
    add_joints(in_joints_0, in_weights_0, r0, r1, r2);
#if SKIN_INFLUENCES > 4
    add_joints(in_joints_1, in_weights_1, r0, r1, r2);
#endif
    vec4 p = vec4(position, 1.0);
    position = vec3(dot(r0, p), dot(r1, p), dot(r2, p));
    mat3 linear = transpose(mat3(r0.xyz, r1.xyz, r2.xyz));
    vec3 c0 = linear[0], c1 = linear[1], c2 = linear[2];
    mat3 cofactor = mat3(cross(c1, c2), cross(c2, c0), cross(c0, c1));  // inverse transpose x determinant
    normal = cofactor * normal * (dot(c0, cross(c1, c2)) < 0.0 ? -1.0 : 1.0);
    tangent.xyz = linear * tangent.xyz;
#endif
}
