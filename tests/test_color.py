"""Colour matrices after Haeberli: the algebra on the CPU, and the GPU pass
against NumPy applying the same matrix."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.effects import ColorMatrix, ColorMatrixOptions, color_matrix
from demoengine.effects.color import LUMINANCE, brightness, contrast, hue_rotation, saturation
from demoengine.errors import ConfigError
from demoengine.gpu import RenderTarget, Texture2D

RNG = np.random.default_rng(5)


def apply(matrix: np.ndarray, rgb: np.ndarray) -> np.ndarray:
    """A 4x4 colour matrix applied to (..., 3) colours."""
    return rgb @ matrix[:3, :3].T + matrix[:3, 3]


@pytest.mark.parametrize("angle", [0.3, 1.0, -2.2, 5.0])
def test_hue_rotation_keeps_grey_and_the_distance_from_grey(angle):
    greys = np.linspace(0, 1, 5)[:, None] * np.ones(3)
    np.testing.assert_allclose(apply(hue_rotation(angle), greys), greys, atol=1e-12)
    colors = RNG.uniform(0, 1, (20, 3))
    rotated = apply(hue_rotation(angle), colors)
    np.testing.assert_allclose(rotated.mean(axis=1), colors.mean(axis=1), atol=1e-12)
    off_grey = lambda c: np.linalg.norm(c - c.mean(axis=1, keepdims=True), axis=1)
    np.testing.assert_allclose(off_grey(rotated), off_grey(colors), atol=1e-12)


def test_a_third_of_a_turn_of_hue_cycles_the_primaries():
    np.testing.assert_allclose(apply(hue_rotation(2 * math.pi / 3), np.eye(3)), np.roll(np.eye(3), 1, axis=1),
                               atol=1e-12)


@pytest.mark.parametrize("amount", [0.0, 0.4, 1.0, 2.5])
def test_saturation_keeps_grey_and_luminance(amount):
    greys = np.linspace(0, 1, 5)[:, None] * np.ones(3)
    np.testing.assert_allclose(apply(saturation(amount), greys), greys, atol=1e-12)
    colors = RNG.uniform(0, 1, (20, 3))
    np.testing.assert_allclose(apply(saturation(amount), colors) @ LUMINANCE, colors @ LUMINANCE, atol=1e-12)


def test_saturation_zero_gives_the_luminance():
    colors = RNG.uniform(0, 1, (20, 3))
    np.testing.assert_allclose(apply(saturation(0.0), colors), np.repeat((colors @ LUMINANCE)[:, None], 3, 1),
                               atol=1e-12)


def test_brightness_scales_about_black_and_contrast_about_mid_grey():
    colors = RNG.uniform(0, 1, (20, 3))
    np.testing.assert_allclose(apply(brightness(0.5), colors), colors * 0.5)
    np.testing.assert_allclose(apply(contrast(0.0), colors), np.full_like(colors, 0.5))
    np.testing.assert_allclose(apply(contrast(2.0), np.full((1, 3), 0.5)), [[0.5, 0.5, 0.5]])
    np.testing.assert_allclose(apply(contrast(2.0), colors), (colors - 0.5) * 2 + 0.5)


def test_the_grade_applies_hue_then_saturation_then_brightness_then_contrast():
    options = ColorMatrixOptions(hue=0.7, saturation=0.3, brightness=1.4, contrast=1.6)
    colors = RNG.uniform(0, 1, (10, 3))
    stepwise = colors
    for step in (hue_rotation(0.7), saturation(0.3), brightness(1.4), contrast(1.6)):
        stepwise = apply(step, stepwise)
    np.testing.assert_allclose(apply(color_matrix(options), colors), stepwise, atol=1e-12)
    # the order matters: brightness and contrast do not commute
    assert not np.allclose(brightness(1.4) @ contrast(1.6), contrast(1.6) @ brightness(1.4))


def test_options_are_range_checked():
    with pytest.raises(ConfigError, match="saturation"):
        ColorMatrixOptions(saturation=-1.0)


def grade_on_gpu(device, image: np.ndarray, *grades: ColorMatrixOptions) -> np.ndarray:
    """Run ColorMatrix passes in order over a float image; return the result.
    The image goes up bottom row first, as a rendered frame is stored, so
    that the target reads back the right way up."""
    height, width = image.shape[:2]
    source = Texture2D.from_array(device, image[::-1].astype(np.float32), format="rgba32f")
    targets = [RenderTarget(device, (width, height), color=("rgba32f",), depth=None) for _ in grades]
    passes = [ColorMatrix(device, g) for g in grades]
    try:
        texture = source
        for p, target in zip(passes, targets):
            p.apply(None, texture, target)
            texture = target.color_textures[0]
        return targets[-1].read()
    finally:
        for resource in (source, *targets, *passes):
            resource.release()


def test_the_gpu_pass_equals_numpy_on_a_random_image(device):
    image = RNG.uniform(0, 1, (48, 64, 4))
    options = ColorMatrixOptions(hue=1.1, saturation=1.7, brightness=0.8, contrast=1.3)
    got = grade_on_gpu(device, image, options)
    expected = np.clip(apply(color_matrix(options), image[..., :3]), 0, 1)
    assert np.abs(got[..., :3] - expected).max() <= 1 / 255


def test_passes_in_sequence_equal_one_pass_of_their_product_in_that_order(device):
    image = RNG.uniform(0.2, 0.8, (16, 16, 4))
    first, second = ColorMatrixOptions(brightness=1.3), ColorMatrixOptions(contrast=1.5)
    chained = grade_on_gpu(device, image, first, second)
    combined = grade_on_gpu(device, image, ColorMatrixOptions(brightness=1.3, contrast=1.5))
    reversed_order = grade_on_gpu(device, image, second, first)
    assert np.abs(chained - combined)[..., :3].max() <= 1 / 255
    np.testing.assert_allclose(combined[..., :3], np.clip(apply(contrast(1.5) @ brightness(1.3), image[..., :3]), 0, 1),
                               atol=1 / 255)
    assert np.abs(reversed_order - combined)[..., :3].max() > 0.05


def test_a_pass_follows_its_grade_when_it_changes_between_frames(device):
    """The pass composes its matrix once per grade: changed options are drawn, unchanged ones kept."""
    image = RNG.uniform(0.2, 0.8, (8, 8, 4))
    source = Texture2D.from_array(device, image[::-1].astype(np.float32), format="rgba32f")
    target = RenderTarget(device, (8, 8), color=("rgba32f",), depth=None)
    grade = ColorMatrix(device, ColorMatrixOptions(saturation=0.5))
    try:
        frames = []
        for value in (0.5, 0.5, 0.0, 2.0):
            grade.options.saturation = value
            grade.apply(None, source, target)
            expected = np.clip(apply(color_matrix(ColorMatrixOptions(saturation=value)), image[..., :3]), 0, 1)
            frames.append(target.read()[..., :3])
            assert np.abs(frames[-1] - expected).max() <= 1 / 255, value
        assert np.abs(frames[2] - frames[1]).max() > 0.05
    finally:
        for resource in (source, target, grade):
            resource.release()
