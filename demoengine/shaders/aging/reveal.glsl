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
