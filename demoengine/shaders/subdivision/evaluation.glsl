#pragma once
// Each tessellated vertex of a patch table, evaluated by its owner
// (subdivision/tessellated.glsl: vertices on a shared side are the same
// arithmetic on the same numbers from either patch), handing the fragment
// stage what render/mesh.vert.glsl does: the limit position and normal, a
// tangent along the texture's u (from the patch's derivatives and the
// face-varying coordinates'), the coordinates and the value carried in the
// points' w (baked occlusion). With a displacement map (HAS_DISPLACEMENT_MAP,
// from the surface's parameters) the point moves along the limit normal by
// displacement_scale x (height - displacement_midlevel), and the normal
// follows the height's slope. In the capture pass each vertex on a side is a
// point on its own texel, side 4 g + k's step s at element
// (4 g + k) (MAX_TESS_LEVEL + 1) + s, and inside vertices are dropped.
// A stage file includes this after its version line (and a surface's
// parameters, when it displaces): subdivision/surface.tese.glsl, or the
// renderer's composed stage (render/variants.py).
layout(quads, equal_spacing, ccw) in;
#ifdef PASS_CAPTURE
layout(point_mode) in;
#endif
#include "render/frame.glsl"
#include "render/instances.glsl"
#include "subdivision/tessellated.glsl"

patch in int tcs_patch;

#ifndef MAX_TESS_LEVEL
#define MAX_TESS_LEVEL 64
#endif

#ifndef HAS_NORMAL
#define HAS_NORMAL  // a limit surface always has its normal
#endif
#include "render/vertex_outputs.glsl"

// The face-varying texture coordinates' derivatives along the patch's u and v.
void texcoord_derivatives(int patch_index, vec2 uv, out vec2 t_u, out vec2 t_v) {
    int base = 4 * patch_index;
    vec2 c0 = patch_texcoords[base], c1 = patch_texcoords[base + 1];
    vec2 c2 = patch_texcoords[base + 2], c3 = patch_texcoords[base + 3];
    t_u = mix(c1 - c0, c2 - c3, uv.y);
    t_v = mix(c3 - c0, c2 - c1, uv.x);
}

// A tangent along the texture's s: [p_s p_t] = [p_u p_v] J^-1 for J = d(s, t)/d(u, v); w makes the
// bitangent, (normal x tangent) w as glTF defines it, run against t: glTF's t runs down the image and a
// normal map's +Y up it (the frame render/surface.glsl's tangent_frame makes from screen derivatives).
vec4 texture_tangent(vec2 t_u, vec2 t_v, vec3 p_u, vec3 p_v, vec3 normal) {
    float det = t_u.x * t_v.y - t_v.x * t_u.y;
    if (abs(det) < 1e-20) {
        return vec4(normalize(p_u), 1.0);
    }
    vec3 p_s = (p_u * t_v.y - p_v * t_u.y) / det;
    vec3 p_t = (p_v * t_u.x - p_u * t_v.x) / det;
    return vec4(normalize(p_s), dot(cross(normal, p_s), p_t) > 0.0 ? -1.0 : 1.0);
}

#ifdef HAS_DISPLACEMENT_MAP
float displacement_height(vec2 texcoord) {
    vec2 st = (u_displacement_map_transform * vec3(texcoord, 1.0)).xy;
    return textureLod(u_displacement_map, st, 0.0).r;
}

// The point moved along the normal, and the derivatives moved with it (the height's slope
// from the map's texels either side, the normal's own change left out).
void displace(vec2 texcoord, vec2 t_u, vec2 t_v, vec3 normal, inout vec4 p, inout vec4 p_u, inout vec4 p_v) {
    vec2 texel = 1.0 / vec2(textureSize(u_displacement_map, 0));
    float height = displacement_height(texcoord);
    vec2 slope = vec2(displacement_height(texcoord + vec2(texel.x, 0.0)) -
                      displacement_height(texcoord - vec2(texel.x, 0.0)),
                      displacement_height(texcoord + vec2(0.0, texel.y)) -
                      displacement_height(texcoord - vec2(0.0, texel.y))) / (2.0 * texel);
    p.xyz += normal * (u_displacement_scale * (height - u_displacement_midlevel));
    p_u.xyz += normal * (u_displacement_scale * dot(slope, t_u));
    p_v.xyz += normal * (u_displacement_scale * dot(slope, t_v));
}
#endif

void main() {
    int owner;
    vec2 uv;
    vertex_owner(tcs_patch, gl_TessCoord.xy, owner, uv);
    precise vec4 p;
    vec4 p_u, p_v;
    evaluate_at(owner, uv, p, p_u, p_v);
    vec3 normal = cross(p_u.xyz, p_v.xyz);
    normal /= max(length(normal), 1e-30);
    vec2 t_u, t_v;
    texcoord_derivatives(owner, uv, t_u, t_v);
    vec2 texcoord = patch_texcoord(owner, uv);
#ifdef HAS_DISPLACEMENT_MAP
    displace(texcoord, t_u, t_v, normal, p, p_u, p_v);
    vec3 displaced = cross(p_u.xyz, p_v.xyz);
    normal = displaced / max(length(displaced), 1e-30);
#endif
#ifdef PASS_CAPTURE
    int k = vertex_side(gl_TessCoord.xy);
    int side = 4 * tcs_patch + k;
    int element = side * (MAX_TESS_LEVEL + 1) + vertex_step(gl_TessCoord.xy, k, side_level(max(side, 0)));
    vec2 pixel = vec2(element % int(u_frame.y), element / int(u_frame.y)) + 0.5;
    gl_Position = k < 0 ? vec4(2.0, 2.0, 0.0, 1.0) : vec4(pixel / u_frame.yz * 2.0 - 1.0, 0.0, 1.0);
    gl_PointSize = 1.0;
    v_world = p.xyz;
    v_normal = normal;
#else
    mat4 model = INSTANCE.model;
    precise vec4 world = model * vec4(p.xyz, 1.0);
    v_world = world.xyz;
    v_normal = INSTANCE.normal_matrix * normal;
    gl_Position = u_view_projection * world;
#endif
#ifdef HAS_TANGENT
    vec4 tangent = texture_tangent(t_u, t_v, p_u.xyz, p_v.xyz, normal);
    v_tangent = vec4(mat3(INSTANCE.model) * tangent.xyz, tangent.w);
#endif
#ifdef HAS_TEXCOORD_0
    v_texcoord_0 = texcoord;
#endif
#ifdef HAS_COLOR_0
    v_color = patch_color(tcs_patch, gl_TessCoord.xy);  // the drawn patch's own face, not the owner's
#endif
#ifdef HAS_OCCLUSION
    v_occlusion = p.w;
#endif
#ifdef HAS_TRANSMISSION
    v_model_scale = model_scale(INSTANCE.model);
#endif
#if INSTANCE_SLOTS > 0
    for (int i = 0; i < INSTANCE_SLOTS; ++i) {
        v_instance[i] = INSTANCE.params[i];
    }
#endif
}
