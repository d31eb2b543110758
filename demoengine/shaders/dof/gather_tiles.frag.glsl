#version 410 core
// Gather depth of field, second pass: per TILE x TILE tile, the largest
// circle-of-confusion radius (pixels) within u_reach tiles of it, so that a
// pixel gathers from as far as any blurry neighbour can spread onto it and
// no farther.
uniform sampler2D u_prepared;   // alpha: signed radius in pixels
uniform int u_reach;            // tiles either side to include

layout(location = 0) out vec4 frag_color;

void main() {
    ivec2 size = textureSize(u_prepared, 0);
    ivec2 tile = ivec2(gl_FragCoord.xy);
    ivec2 first = max((tile - u_reach) * TILE, ivec2(0));
    ivec2 last = min((tile + u_reach + 1) * TILE, size) - 1;
    float largest = 0.0;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            largest = max(largest, abs(texelFetch(u_prepared, ivec2(x, y), 0).a));
        }
    }
    frag_color = vec4(largest, 0.0, 0.0, 1.0);
}
