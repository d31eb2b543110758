#version 410 core
// The last HDR step: the (pre-exposed) linear colour clamped and encoded to
// sRGB for an 8-bit target; into an sRGB target (TARGET_ENCODES) the linear
// value is written and the target's own encoding is used; into a float
// target (LINEAR_OUTPUT) the linear value as it is, beyond 1 too; DECODE
// turns display values (after display-stage passes) back into linear ones.
#include "lib/color.glsl"

uniform sampler2D u_color;

in vec2 v_uv;
layout(location = 0) out vec4 frag_color;

void main() {
    vec4 hdr = texture(u_color, v_uv);
#if defined(TARGET_ENCODES)
    frag_color = clamp(hdr, 0.0, 1.0);
#elif defined(LINEAR_OUTPUT)
    frag_color = hdr;
#elif defined(DECODE)
    frag_color = vec4(srgb_to_linear(clamp(hdr.rgb, 0.0, 1.0)), clamp(hdr.a, 0.0, 1.0));
#else
    frag_color = vec4(linear_to_srgb(hdr.rgb), clamp(hdr.a, 0.0, 1.0));
#endif
}
