#pragma once
// What the mesh vertex stage hands every surface, and the shared surface
// helpers: texture coordinates per slot, the shading normal (flat from
// derivatives without vertex normals, flipped on back faces of double-sided
// materials), the tangent frame (vertex tangents, or a cotangent frame from
// derivatives when the mesh has none) and tangent-space normal mapping.
#include "render/varyings.glsl"

vec2 slot_uv(int set, mat3 transform) {
    vec2 uv = set == 1 ? v_texcoord_1 : v_texcoord_0;
    return (transform * vec3(uv, 1.0)).xy;
}

vec3 geometric_normal() {
#ifdef HAS_NORMAL
    vec3 n = normalize(v_normal);
#else
    vec3 n = normalize(cross(dFdx(v_world), dFdy(v_world)));
#endif
#ifdef DOUBLE_SIDED
    if (!gl_FrontFacing) {
        n = -n;
    }
#endif
    return n;
}

// Occlusion weakened to a strength, as glTF's occlusionTexture/strength
// defines it: 1 + strength (occlusion - 1), so strength 0 leaves the light whole.
float occlusion_at_strength(float occlusion, float strength) {
    return 1.0 + strength * (occlusion - 1.0);
}

// The direction a surface gathers its ambient diffuse light along: the
// baked bent normal (the mean open direction) turned with the shading
// normal's detail, where the mesh has one; else the shading normal.
vec3 ambient_normal(vec3 n, vec3 n_geometric) {
#ifdef HAS_BENT_NORMAL
    vec3 bent = normalize(v_bent_normal);
#ifdef DOUBLE_SIDED
    if (!gl_FrontFacing) {
        bent = -bent;
    }
#endif
    return normalize(bent + (n - n_geometric));
#else
    return n;
#endif
}

// The tangent frame (tangent, bitangent, normal) about shading normal n:
// from the vertex tangents, or a cotangent frame from the derivatives of the
// position and of uv (its tangent and bitangent share one scale, not unit).
mat3 tangent_frame(vec3 n, vec2 uv) {
    vec3 t, b;
#ifdef HAS_TANGENT
    t = normalize(v_tangent.xyz - n * dot(n, v_tangent.xyz));
    b = cross(n, t) * (v_tangent.w < 0.0 ? -1.0 : 1.0);
#else
    vec3 dp1 = dFdx(v_world), dp2 = dFdy(v_world);
    vec2 duv1 = dFdx(uv), duv2 = dFdy(uv);
    vec3 dp2perp = cross(dp2, n), dp1perp = cross(n, dp1);
    t = dp2perp * duv1.x + dp1perp * duv2.x;
    b = dp2perp * duv1.y + dp1perp * duv2.y;
    float inv = inversesqrt(max(max(dot(t, t), dot(b, b)), 1e-20));
    t *= inv;
    b *= -inv;   // glTF's v runs down the image; the bitangent follows +v upwards
#endif
    return mat3(t, b, n);
}

// A normal bumped by a height field (world units) from its screen-space derivatives, Mikkelsen's surface
// gradient ("Bump Mapping Unparametrized Surfaces on the GPU", 2010): no tangent frame, so a height read
// along any texture coordinates bends the normal the right way. Call it in uniform control flow.
vec3 height_bumped_normal(vec3 n, float height) {
    vec3 dp_dx = dFdx(v_world), dp_dy = dFdy(v_world);
    vec3 r1 = cross(dp_dy, n), r2 = cross(n, dp_dx);
    float det = dot(dp_dx, r1);
    vec3 gradient = sign(det) * (dFdx(height) * r1 + dFdy(height) * r2);
    return normalize(abs(det) * n - gradient);
}

// Tangent-space normal t_normal (components in [-1, 1]) to world space.
vec3 perturb_normal(vec3 n, vec3 t_normal, vec2 uv, float scale) {
    t_normal.xy *= scale;
    return normalize(tangent_frame(n, uv) * t_normal);
}

// glTF's alpha modes: MASK discards below the cutoff (u_alpha_cutoff, in the
// surface's generated parameter block), BLEND keeps the alpha as coverage,
// OPAQUE ignores it (a surface covers its pixel: alpha 1).
float surface_alpha(float alpha) {
#ifdef ALPHA_MASK
    if (alpha < u_alpha_cutoff) {
        discard;
    }
#endif
#ifdef ALPHA_BLEND
    return alpha;
#else
    return 1.0;
#endif
}
