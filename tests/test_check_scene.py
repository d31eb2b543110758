"""The check scene: objects where the projection puts them, a shadow where
the light direction puts it, the background in sRGB."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.demos import check
from demoengine.geometry import transforms
from demoengine.output import write_image
from demoengine.render import Renderer

WIDTH, HEIGHT = 160, 120


@pytest.fixture(scope="module")
def renderer(device):
    r = Renderer(device)
    yield r
    r.release()


@pytest.fixture(scope="module")
def frame(renderer):
    return check.render_check(renderer, (WIDTH, HEIGHT))


def pixel_of(point):
    """Row and column of a world point in the check camera's image."""
    view, projection = check.camera_matrices(WIDTH / HEIGHT)
    ndc = transforms.transform_points(projection @ view, [point])[0]
    column = (ndc[0] + 1) / 2 * WIDTH
    row = (1 - ndc[1]) / 2 * HEIGHT
    assert 3 <= column < WIDTH - 3 and 3 <= row < HEIGHT - 3, "point outside the image"
    return int(row), int(column)


def luminance_around(image, point, half=3):
    row, column = pixel_of(point)
    patch = image[row - half:row + half + 1, column - half:column + half + 1, :3].astype(np.float64) / 255
    linear = np.where(patch <= 0.04045, patch / 12.92, ((patch + 0.055) / 1.055) ** 2.4)
    return float((linear @ [0.2126, 0.7152, 0.0722]).mean())


def test_frame_shape_and_type(frame):
    assert frame.shape == (HEIGHT, WIDTH, 4) and frame.dtype == np.uint8
    assert np.all(frame[..., 3] == 255)


def test_the_cube_casts_its_shadow_along_the_light(frame, artifacts):
    to_light = check.LIGHT_DIRECTION / np.linalg.norm(check.LIGHT_DIRECTION)
    top_centre = transforms.transform_points(check.CUBE_MODEL, [[0.0, 0.5, 0.0]])[0]
    shadow = top_centre - to_light * (top_centre[1] / to_light[1])   # where it meets the floor
    lit = np.array([0.6, 0.0, 2.2])                                   # open floor, in view
    shadowed, open_floor = luminance_around(frame, shadow), luminance_around(frame, lit)
    if not shadowed < 0.5 * open_floor:
        write_image(artifacts / "check.png", frame)
    assert shadowed < 0.5 * open_floor, (shadowed, open_floor)


def test_objects_appear_where_the_projection_puts_them(frame):
    row, column = pixel_of(check.SPHERE_CENTRE)
    r, g, b = frame[row - 2:row + 3, column - 2:column + 3, :3].reshape(-1, 3).mean(axis=0)
    assert b > r + 20  # the blue sphere
    row, column = pixel_of(check.CUBE_MODEL[:3, 3] + [0.0, 0.3, 0.0])
    r, g, b = frame[row - 2:row + 3, column - 2:column + 3, :3].reshape(-1, 3).mean(axis=0)
    assert r > b + 20  # the orange cube


def test_the_background_is_the_sky_colour_encoded_to_srgb(frame):
    c = np.array(check.SKY_COLOR)
    srgb = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055) * 255
    np.testing.assert_allclose(frame[0, 0, :3], srgb, atol=1.5)
