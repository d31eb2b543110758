"""Image-based lighting: what an :class:`~demoengine.scene.Environment` is
baked into, once per environment and device, and how the frame's uniform
block carries it.

- ``source``: the environment's faces with their full mip chain, which the
  filters read;
- ``specular``: the split-sum prefiltered cube, one mip level per
  roughness (level k is GGX at perceptual roughness k / (levels - 1)),
  importance sampled on the GPU;
- ``irradiance``: the radiance a white Lambertian surface facing each
  direction reflects (irradiance / pi), the source convolved with the
  clamped cosine over its texels in NumPy (geometry/irradiance.py): the
  diffuse light of every surface;
- ``sh``: the nine spherical-harmonic coefficients of the radiance (NumPy,
  exact over the texels), for what needs the light's bands apart (the
  pre-integrated skin scales bands 1 and 2); nine coefficients ring on a
  bright sky (10-17% high at the sides, 15% low below), so they are not the
  diffuse light;
- ``hilight``: the seed's pass-through light, the environment averaged over
  a cosine-power lobe about each direction (indexed by the eye direction);
- shared by every environment, registered as lookup tables
  (render/tables.py): the split-sum BRDF table and the seed's
  normalization cube (each texel its direction, encoded as 0.5 d + 0.5).

The bakes are compute stages (OpenGL 4.3).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..geometry.irradiance import cosine_convolution
from ..geometry.spherical_harmonics import irradiance_weights, project_sh9
from ..gpu import Device, SamplerState, Texture2D, TextureCube
from ..gpu.compute import require_compute
from ..geometry.cubemap import face_directions
from ..scene import Environment
from .tables import computed_table, register_table

#: Roughness levels of the specular cube (its mip levels, from its face size down).
SPECULAR_LEVELS = 6
SPECULAR_SIZE = 128
IRRADIANCE_SIZE = 32
HILIGHT_SIZE = 32
#: The cosine power of the hilight lobe.
HILIGHT_POWER = 4.0
BRDF_LUT_SIZE = 64
NORMALIZATION_SIZE = 32
#: Importance samples per texel: the prefilter's first level (each rougher level, a quarter of the
#: texels, gets twice as many: its wider lobe reads more of the source) and the BRDF table.
PREFILTER_SAMPLES = 256
#: The hilight lobe is wide: more samples keep its filtered lookups from blurring it further.
HILIGHT_SAMPLES = 512
BRDF_SAMPLES = 8192


@dataclass
class EnvironmentMaps:
    """The baked maps of one environment (see the module docstring)."""

    source: TextureCube
    specular: TextureCube
    irradiance: TextureCube
    hilight: TextureCube
    sh: np.ndarray  # (9, 3) radiance coefficients

    def release(self) -> None:
        """Free the cube maps."""
        for texture in (self.source, self.specular, self.irradiance, self.hilight):
            texture.release()


def _run_filter(device: Device, source: TextureCube, target: TextureCube, level: int, defines: dict,
                samples: int, **uniforms) -> None:
    program = device.programs.compute("ibl/prefilter.comp.glsl", defines)
    size = max(1, target.size >> level)
    program.bind_texture("u_source", source)
    program.bind_image(0, target, level)
    program.set("u_size", size)
    program.set("u_source_size", source.size)
    program.set("u_samples", samples)
    for name, value in uniforms.items():
        program.set(name, value)
    groups = (size + 7) // 8
    program.run(groups, groups, 6)


def bake_environment(device: Device, environment: Environment) -> EnvironmentMaps:
    """Bake ``environment`` on ``device``: the source cube and its mips, the
    prefiltered specular levels, the SH coefficients and irradiance cube,
    the hilight cube."""
    require_compute(device, "baking an environment for image-based lighting")
    faces = environment.faces
    rgba = np.concatenate([faces, np.ones(faces.shape[:3] + (1,), np.float32)], axis=-1)
    source = TextureCube.from_faces(device, rgba, format="rgba16f", label=f"{environment.name}-source")
    source.build_mipmaps()
    source.set_sampling(SamplerState(wrap="clamp"))
    specular_size = min(SPECULAR_SIZE, environment.size)
    levels = min(SPECULAR_LEVELS, 1 + int(np.log2(specular_size)))
    specular = TextureCube(device, specular_size, "rgba16f", label=f"{environment.name}-specular")
    specular.build_mipmaps(levels)
    specular.set_sampling(SamplerState(wrap="clamp"))
    for level in range(levels):
        _run_filter(device, source, specular, level, {"LOBE_GGX": True}, PREFILTER_SAMPLES << level,
                    u_roughness=level / max(levels - 1, 1))
    hilight = TextureCube(device, HILIGHT_SIZE, "rgba16f", label=f"{environment.name}-hilight")
    _run_filter(device, source, hilight, 0, {"LOBE_COSINE_POWER": True}, HILIGHT_SAMPLES, u_power=HILIGHT_POWER)
    hilight.set_sampling(SamplerState(mipmap=None, wrap="clamp"))
    diffuse = cosine_convolution(faces, IRRADIANCE_SIZE)
    diffuse = np.concatenate([diffuse, np.ones(diffuse.shape[:3] + (1,))], axis=-1).astype(np.float32)
    irradiance = TextureCube.from_faces(device, diffuse, format="rgba16f", label=f"{environment.name}-irradiance")
    irradiance.set_sampling(SamplerState(mipmap=None, wrap="clamp"))
    return EnvironmentMaps(source, specular, irradiance, hilight, project_sh9(faces))


def brdf_lut(device: Device) -> Texture2D:
    """The split-sum BRDF table (BRDF_LUT_SIZE square, rg16f): (A, B) by (n.v, roughness), each from 0
    to 1 inclusive. Every lit pbr draw reads it (its ambient and its multiple-scattering compensation),
    so a device without compute shaders gets it from :func:`split_sum_table` (the same samples, in NumPy)."""
    if not device.capabilities.compute:
        table = Texture2D(device, (BRDF_LUT_SIZE, BRDF_LUT_SIZE), "rg16f", label="brdf-lut")
        table.set_sampling(SamplerState(mipmap=None, wrap="clamp"))
        table.write(split_sum_table(BRDF_LUT_SIZE, BRDF_SAMPLES).astype(np.float32))
        return table
    return computed_table(device, "the split-sum BRDF table", "ibl/brdf_lut.comp.glsl",
                          (BRDF_LUT_SIZE, BRDF_LUT_SIZE), "rg16f", "brdf-lut", u_size=BRDF_LUT_SIZE,
                          u_samples=BRDF_SAMPLES)


def split_sum_table(size: int, samples: int) -> np.ndarray:
    """The split-sum table in NumPy, as ``ibl/brdf_lut.comp.glsl`` makes it: (size, size, 2) of (A, B),
    rows roughness y / (size - 1), columns n.v = max(x / (size - 1), 1e-3), by GGX importance sampling of
    ``samples`` Hammersley points with the height-correlated Smith visibility."""
    i = np.arange(samples, dtype=np.uint64)
    reversed_bits = np.zeros(samples, dtype=np.uint64)
    for bit in range(32):
        reversed_bits |= ((i >> np.uint64(bit)) & np.uint64(1)) << np.uint64(31 - bit)
    u1, u2 = i / samples, reversed_bits.astype(np.float64) / 2.0 ** 32
    n_dot_v = np.maximum(np.arange(size) / (size - 1), 1e-3)[:, None]
    v_x = np.sqrt(1.0 - n_dot_v ** 2)
    table = np.zeros((size, size, 2))
    for row in range(size):  # one roughness at a time: (size, samples) values, not size times more
        a2 = (row / (size - 1)) ** 4  # alpha = roughness^2, squared
        cos_h = np.sqrt((1.0 - u2) / (1.0 + (a2 - 1.0) * u2))
        sin_h = np.sqrt(np.maximum(1.0 - cos_h ** 2, 0.0))
        v_dot_h = v_x * sin_h * np.cos(2.0 * np.pi * u1) + n_dot_v * cos_h
        n_dot_l = 2.0 * v_dot_h * cos_h - n_dot_v
        valid = (n_dot_l > 0.0) & (v_dot_h > 0.0)
        n_dot_l = np.where(valid, n_dot_l, 1.0)
        visibility = 0.5 / (n_dot_l * np.sqrt(n_dot_v ** 2 * (1.0 - a2) + a2)
                            + n_dot_v * np.sqrt(n_dot_l ** 2 * (1.0 - a2) + a2))
        g = np.where(valid, 4.0 * visibility * v_dot_h * n_dot_l / cos_h, 0.0)
        fc = (1.0 - np.clip(v_dot_h, 0.0, 1.0)) ** 5
        table[row] = np.stack([(g * (1.0 - fc)).mean(axis=-1), (g * fc).mean(axis=-1)], axis=-1)
    return table


def normalization_cube(device: Device) -> TextureCube:
    """The seed's normalization cube: every texel its unit direction as 0.5 d + 0.5 (rgba8)."""
    encoded = np.rint((face_directions(NORMALIZATION_SIZE) * 0.5 + 0.5) * 255.0)
    faces = np.concatenate([encoded, np.full(encoded.shape[:3] + (1,), 255.0)], axis=-1).astype(np.uint8)
    cube = TextureCube.from_faces(device, faces, format="rgba8", label="normalization-cube")
    cube.set_sampling(SamplerState(mipmap=None, wrap="clamp"))
    return cube


class EnvironmentCache:
    """A renderer's baked environments, one bake each, released with the environment."""

    def __init__(self, device: Device):
        self.device = device
        self._maps: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self.bakes = 0

    def maps(self, environment: Environment) -> EnvironmentMaps:
        """The baked maps of ``environment``, baked on first use."""
        held = self._maps.get(environment)
        if held is None:
            maps = bake_environment(self.device, environment)
            self.bakes += 1
            # Freed once: when the environment dies, or when the cache is released, whichever comes first.
            held = self._maps[environment] = (maps, weakref.finalize(environment, _release_on, self.device, maps))
        return held[0]

    def frame_textures(self, maps: EnvironmentMaps) -> dict[str, list]:
        """The sampler uniforms of render/environment.glsl an environment's bake fills (its tables are
        in render/tables.py)."""
        return {"u_env_specular": [maps.specular], "u_env_irradiance": [maps.irradiance],
                "u_env_hilight": [maps.hilight]}

    def release(self) -> None:
        """Free every bake."""
        for _, release in list(self._maps.values()):
            release()
        self._maps.clear()


def _release_on(device: Device, maps: EnvironmentMaps) -> None:
    """Free a dead environment's bake, unless its device went first."""
    if not device.released:
        maps.release()


def pack_environment(environment: Environment | None, maps: EnvironmentMaps | None) -> np.ndarray:
    """The environment's part of the ``Lights`` block, 10 vec4s: the diffuse
    polynomial's nine coefficients (render/environment.glsl; irradiance / pi,
    times the intensity), then (intensity, the specular cube's last level,
    cos and sin of the rotation)."""
    data = np.zeros((10, 4), dtype=np.float32)
    if environment is None or maps is None:
        return data.reshape(-1)
    data[:9, :3] = irradiance_weights(maps.sh) / np.pi * environment.intensity
    angle = np.radians(environment.rotation)
    data[9] = (environment.intensity, maps.specular.levels - 1, np.cos(angle), np.sin(angle))
    return data.reshape(-1)


register_table("u_env_brdf", brdf_lut)
register_table("u_env_normalization", normalization_cube)
