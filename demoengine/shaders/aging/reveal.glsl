#pragma once
// Time Machine's reveal and velocity maps (the seed's "Techniques: Reveal
// and Velocity maps"): artists paint when each texel changes, not the
// frames of the change. A reveal map holds a texel's reveal time n; a
// velocity map its rate of change dX/dT (it may ride in another map's alpha).

// The hard switch, as the seed writes it: if (time > n) the new layer, else the old.
float revealed(float time, float reveal_time) {
    return time > reveal_time ? 1.0 : 0.0;
}

// The smooth window: interpolate(old, new, s (time - n)), how far the change has come.
float revealing(float time, float reveal_time, float rate) {
    return clamp(rate * (time - reveal_time), 0.0, 1.0);
}

// A continuous effect from a velocity map: the amount grown by time.
float grown(float time, float velocity) {
    return clamp(velocity * time, 0.0, 1.0);
}

#ifndef AGE_SPAN
#define AGE_SPAN 60.0  // years a reveal map's 0..1 spans
#endif

// A map whose red is each texel's reveal time (over AGE_SPAN years) and green
// a profile (a crack's depth, damage's height): the profile once revealed, else 0.
float revealed_profile(sampler2D map, vec2 uv, float time) {
    vec2 texel = textureLod(map, uv, 0.0).rg;
    return texel.g * revealed(time, texel.r * AGE_SPAN);
}

// The revealed profile's slope per texture-coordinate unit, from the four
// neighbours: a dynamic bump whose growth is the reveal.
vec2 revealed_slope(sampler2D map, vec2 uv, float time) {
    vec2 step = 1.0 / vec2(textureSize(map, 0));
    vec2 across = vec2(step.x, 0.0), up = vec2(0.0, step.y);
    return vec2(revealed_profile(map, uv + across, time) - revealed_profile(map, uv - across, time),
                revealed_profile(map, uv + up, time) - revealed_profile(map, uv - up, time)) / (2.0 * step);
}
