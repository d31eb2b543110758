#version 430 core
// One face of one level of a cube map into a buffer of vec4s, top row first
// (gpu/compute.py's read_cube_level: GL reads back level 0 of a cube only).
layout(local_size_x = 8, local_size_y = 8) in;
layout(IMAGE_FORMAT, binding = 0) readonly uniform imageCube u_image;
layout(std430, binding = 0) writeonly buffer Texels { vec4 texels[]; };
uniform int u_face;
uniform int u_size;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (texel.x >= u_size || texel.y >= u_size) {
        return;
    }
    texels[texel.y * u_size + texel.x] = imageLoad(u_image, ivec3(texel, u_face));
}
