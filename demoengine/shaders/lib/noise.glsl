#pragma once
// Interleaved gradient noise (Jimenez 2014): a per-pixel value in [0, 1) with
// little low-frequency structure, used to rotate sample patterns per pixel.
float interleaved_gradient_noise(vec2 pixel) {
    return fract(52.9829189 * fract(dot(pixel, vec2(0.06711056, 0.00583715))));
}
