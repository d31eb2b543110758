#version 410 core
// A texture times a weight: added into an accumulation buffer, it averages
// renders (the ground-truth depth of field); with weight 1, a copy.
uniform sampler2D u_color;
uniform float u_weight;

in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

void main() {
    frag_color = texture(u_color, v_uv) * u_weight;
}
