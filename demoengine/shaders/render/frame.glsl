#pragma once
// Per-pass data (the camera's, or in a shadow pass the light's view-projection),
// bound once for every program of the pass; declared in render/uniforms.py.
#include "generated/frame_block.glsl"

// From world point p towards the viewer: to the camera, or for an
// orthographic one along its +Z (every pixel sees down the same axis).
vec3 to_viewer(vec3 p) {
    return u_projection[3][3] == 1.0 ? vec3(u_view[0][2], u_view[1][2], u_view[2][2]) : u_camera.xyz - p;
}

// The pass's eye, homogeneous: the point the view-projection sends to
// x = y = w = 0 (w = 0: a direction, for an orthographic pass such as a
// directional light's), found as the null vector of those three rows.
vec4 pass_eye() {
    mat4 m = transpose(u_view_projection);
    vec4 a = m[0], b = m[1], c = m[3];
    return vec4(determinant(mat3(a.yzw, b.yzw, c.yzw)), -determinant(mat3(a.xzw, b.xzw, c.xzw)),
                determinant(mat3(a.xyw, b.xyw, c.xyw)), -determinant(mat3(a.xyz, b.xyz, c.xyz)));
}

vec3 towards_viewer(vec3 p) {
    return normalize(to_viewer(p));
}

vec3 ambient_radiance(vec3 n) {
    return mix(u_ground_color.rgb, u_sky_color.rgb, n.y * 0.5 + 0.5);
}
