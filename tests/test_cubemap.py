"""Cube maps against GL's face-selection table, and panoramas resampled into
them. The reference below is written from the OpenGL 4.5 specification
(table 8.19), independently of demoengine.geometry.cubemap."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.gpu import CUBE_FACES, SamplerState, TextureCube
from demoengine.geometry.cubemap import direction_to_equirect, equirect_to_cube, face_directions

from conftest import run_fragment


def gl_cube_lookup(d):
    """(face, s, t) for a direction, as the GL specification defines them."""
    x, y, z = d
    ax, ay, az = abs(x), abs(y), abs(z)
    if ax >= ay and ax >= az:
        face, sc, tc, ma = (0, -z, -y, ax) if x > 0 else (1, z, -y, ax)
    elif ay >= az:
        face, sc, tc, ma = (2, x, z, ay) if y > 0 else (3, x, -z, ay)
    else:
        face, sc, tc, ma = (4, x, -y, az) if z > 0 else (5, -x, -y, az)
    return face, (sc / ma + 1) / 2, (tc / ma + 1) / 2


N = 5
LOOKUP = """
uniform samplerCube u_cube;
uniform vec3 u_dirs[64];
layout(location = 0) out vec4 c;
void main() { c = texture(u_cube, u_dirs[int(gl_FragCoord.x)]); }
"""


@pytest.fixture
def labelled_cube(device):
    """Each texel holds face * 1000 + row * N + column."""
    face, row, col = np.meshgrid(np.arange(6), np.arange(N), np.arange(N), indexing="ij")
    value = (face * 1000 + row * N + col).astype(np.float32)
    faces = np.stack([value, value, value, np.ones_like(value)], -1)
    cube = TextureCube.from_faces(device, faces)
    cube.set_sampling(SamplerState(filter="nearest", mipmap=None, wrap="clamp"))
    yield cube
    cube.release()


def sample(device, cube, directions):
    dirs = np.zeros((64, 3), np.float32)
    dirs[:len(directions)] = directions
    out = run_fragment(device, LOOKUP, size=(len(directions), 1), textures={"u_cube": cube},
                       params={"u_dirs": dirs})
    return out[0, :, 0]


def test_each_axis_samples_its_face(device, labelled_cube):
    axes = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    got = sample(device, labelled_cube, np.array(axes, np.float32))
    centre = (N // 2) * N + N // 2
    np.testing.assert_array_equal(got, [f * 1000 + centre for f in range(6)])
    assert CUBE_FACES == ("+x", "-x", "+y", "-y", "+z", "-z")


def test_orientation_within_each_face_follows_the_gl_table(device, labelled_cube):
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(64, 3)).astype(np.float32)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    expected = []
    for d in directions.astype(np.float64):
        face, s, t = gl_cube_lookup(d)
        expected.append(face * 1000 + min(int(t * N), N - 1) * N + min(int(s * N), N - 1))
    np.testing.assert_array_equal(sample(device, labelled_cube, directions), expected)


def test_face_directions_land_on_their_own_texels():
    size = 6
    dirs = face_directions(size)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=-1), 1.0)
    for face in range(6):
        for row in range(size):
            for col in range(size):
                f, s, t = gl_cube_lookup(dirs[face, row, col])
                assert (f, int(t * size), int(s * size)) == (face, row, col)


def panorama_of_directions(height):
    """A panorama whose every texel holds the unit direction it looks along."""
    width = 2 * height
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    lon = (u - 0.5) * 2 * np.pi
    colat = v * np.pi
    lon, colat = np.meshgrid(lon, colat)
    return np.stack([np.sin(colat) * np.sin(lon), np.cos(colat), -np.sin(colat) * np.cos(lon)], -1)


def test_panorama_convention_centre_looks_down_minus_z():
    u, v = direction_to_equirect(np.array([[0, 0, -1.0], [1.0, 0, 0], [0, 1.0, 0]]))
    np.testing.assert_allclose(u[:2], [0.5, 0.75])
    np.testing.assert_allclose(v, [0.5, 0.5, 0.0])


def test_equirectangular_resampling_points_each_texel_the_right_way(device):
    pano = panorama_of_directions(128)
    faces = equirect_to_cube(pano, 16)
    reference = face_directions(16)
    angle = np.degrees(np.arccos(np.clip(np.sum(faces * reference, -1) / np.linalg.norm(faces, axis=-1), -1, 1)))
    assert angle.max() < 1.5
    cube = TextureCube.from_faces(device, faces.astype(np.float32), format="rgb32f")
    cube.set_sampling(SamplerState(filter="linear", mipmap=None, wrap="clamp"))
    rng = np.random.default_rng(5)
    directions = rng.normal(size=(64, 3)).astype(np.float32)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    dirs = np.zeros((64, 3), np.float32)
    dirs[:] = directions
    out = run_fragment(device, """
        uniform samplerCube u_cube; uniform vec3 u_dirs[64]; layout(location = 0) out vec4 c;
        void main() { c = vec4(texture(u_cube, u_dirs[int(gl_FragCoord.x)]).rgb, 1.0); }
        """, size=(64, 1), textures={"u_cube": cube}, params={"u_dirs": dirs})[0, :, :3]
    cosine = np.sum(out * directions, -1) / np.linalg.norm(out, axis=-1)
    assert np.degrees(np.arccos(np.clip(cosine, -1, 1))).max() < 2.0
    np.testing.assert_allclose(cube.read("+y")[8, 8], face_directions(16)[2, 8, 8], atol=0.05)
    cube.release()


def test_cube_map_input_errors(device):
    with pytest.raises(ConfigError, match="square"):
        TextureCube.from_faces(device, np.zeros((6, 4, 5, 4), np.uint8))
    with pytest.raises(ConfigError, match="6 faces"):
        TextureCube.from_faces(device, np.zeros((5, 4, 4, 4), np.uint8))
    with pytest.raises(ConfigError, match="missing"):
        TextureCube.from_faces(device, {"+x": np.zeros((4, 4, 4), np.uint8)})
    with pytest.raises(ConfigError):
        equirect_to_cube(np.zeros(10), 4)
