#version 410 core
// A colour times the vertex colour and an optional texture; no lighting.
#include "render/surface.glsl"

uniform vec4 u_color;
#ifdef HAS_COLOR_MAP
uniform sampler2D u_color_map;
uniform mat3 u_color_map_transform;
#endif

layout(location = 0) out vec4 frag_color;

void main() {
    vec4 color = u_color * v_color;
#ifdef HAS_COLOR_MAP
    color *= texture(u_color_map, slot_uv(COLOR_MAP_UV, u_color_map_transform));
#endif
    frag_color = vec4(color.rgb, surface_alpha(color.a));
}
