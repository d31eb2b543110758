#version 430 core
// Pre-integrated skin scattering (Penner and Borshukov 2011): the light a
// ring of radius r = 1 / curvature scatters to a point whose normal makes
// angle theta with the light, the diffusion profile integrated over the ring:
//   D(theta, r) = int cos+(theta + x) R(2 r sin(x / 2)) dx / int R(2 r sin(x / 2)) dx
// over x in [-pi, pi], clipped to where the profile reaches. Column x: n.l
// from -1 to 1; row y: sqrt(curvature / PROFILE_MAX_CURVATURE) (skin/profile.glsl).
#include "skin/profile.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba16f, binding = 0) writeonly uniform image2D u_target;
uniform ivec2 u_size;
uniform int u_steps;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (texel.x >= u_size.x || texel.y >= u_size.y) {
        return;
    }
    float n_dot_l = float(texel.x) / float(u_size.x - 1) * 2.0 - 1.0;
    float s = float(texel.y) / float(u_size.y - 1);
    float curvature = max(s * s * PROFILE_MAX_CURVATURE, 1e-5);
    float radius = 1.0 / curvature;
    float theta = acos(clamp(n_dot_l, -1.0, 1.0));
    float reach = PROFILE_REACH / (2.0 * radius) < 1.0 ? 2.0 * asin(PROFILE_REACH / (2.0 * radius)) : 3.14159265359;
    float dx = 2.0 * reach / float(u_steps);
    vec3 lit = vec3(0.0), total = vec3(0.0);
    for (int i = 0; i < u_steps; ++i) {
        float x = -reach + (float(i) + 0.5) * dx;
        vec3 r = diffusion_profile(2.0 * radius * sin(0.5 * abs(x)));
        lit += max(cos(theta + x), 0.0) * r;
        total += r;
    }
    imageStore(u_target, texel, vec4(lit / total, 1.0));
}
