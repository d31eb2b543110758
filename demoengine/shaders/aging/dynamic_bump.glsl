#pragma once
// Time Machine's dynamic bump: a height that grows with time (height map x
// growth map x time: the height in .r, its growth per year in .a), its
// normal recomputed per pixel from the heights either side at the mip level
// the pixel covers, so bumps grow, and merge as the level coarsens. The
// heights' scale turns them into texture-coordinate units; the normal is in
// tangent space (+z out of the surface). Two paths: four dependent fetches
// of the neighbours, or one fetch of a surround map (lookup/surround.py:
// each texel holds its left, right, lower and upper neighbours' height x
// growth, so one read gives both slopes).

// The slope of height x growth x time x scale, per texture-coordinate unit, from the four neighbours.
vec2 dynamic_bump_slope(sampler2D heights, vec2 uv, float lod, float time, float scale) {
    vec2 step = exp2(lod) / vec2(textureSize(heights, 0));
    vec4 left = textureLod(heights, uv - vec2(step.x, 0.0), lod);
    vec4 right = textureLod(heights, uv + vec2(step.x, 0.0), lod);
    vec4 down = textureLod(heights, uv - vec2(0.0, step.y), lod);
    vec4 up = textureLod(heights, uv + vec2(0.0, step.y), lod);
    vec2 difference = vec2(right.r * right.a - left.r * left.a, up.r * up.a - down.r * down.a);
    return difference * (time * scale) / (2.0 * step);
}

// The same slope from a surround map's one texel (left, right, lower, upper in r, g, b, a). Its
// coarser levels average the finest level's neighbours, so their differences are the mean of the
// finest central differences under the texel, taken a finest texel either side: the box-filtered
// slope (the four fetches' coarser levels take theirs across two coarse texels, a wider filter).
vec2 surround_bump_slope(sampler2D surround, vec2 uv, float lod, float time, float scale) {
    vec2 step = 1.0 / vec2(textureSize(surround, 0));
    vec4 around = textureLod(surround, uv, lod);
    return vec2(around.g - around.r, around.a - around.b) * (time * scale) / (2.0 * step);
}

vec3 bump_normal(vec2 slope) {
    return normalize(vec3(-slope, 1.0));
}
