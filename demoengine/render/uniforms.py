"""The per-pass and per-frame uniform blocks, packed in std140 layout with
NumPy. The GLSL side is ``shaders/render/frame.glsl`` and
``shaders/render/lights.glsl``; the two must change together (a test packs
known values and reads them back through a shader)."""

from __future__ import annotations

import math

import numpy as np

#: Lights one frame can hold, and shadow maps among them; kept in step with the GLSL defines.
MAX_LIGHTS = 8
MAX_SHADOWS = 4

#: Floats of one light in the Lights block: position and range, direction, colour, spot, mask.
LIGHT_FLOATS = 20
#: Each light kind's number in the LIGHT_KINDS define of a program variant.
LIGHT_KIND_CODES = {"directional": 0, "point": 1, "spot": 2}


def _column_major(matrix: np.ndarray) -> np.ndarray:
    return np.asarray(matrix, dtype=np.float32).T.reshape(-1)


def pack_frame(view: np.ndarray, projection: np.ndarray, camera_position, exposure: float,
               sky_color, ground_color, time: float, viewport_size) -> bytes:
    """The ``Frame`` block: view, projection and their product; camera position
    and exposure; the ambient hemisphere; time and viewport size."""
    data = np.zeros(3 * 16 + 4 * 4, dtype=np.float32)
    data[0:16] = _column_major(view)
    data[16:32] = _column_major(projection)
    data[32:48] = _column_major(np.asarray(projection, np.float64) @ np.asarray(view, np.float64))
    data[48:51], data[51] = camera_position, exposure
    data[52:55] = sky_color
    data[56:59] = ground_color
    data[60], data[61], data[62] = time, viewport_size[0], viewport_size[1]
    return data.tobytes()


def spot_scale_offset(inner: float, outer: float) -> tuple[float, float]:
    """KHR_lights_punctual's angular attenuation as a scale and offset on the
    cosine: attenuation = clamp(cos * scale + offset, 0, 1)^2."""
    scale = 1.0 / max(1e-3, math.cos(inner) - math.cos(outer))
    return scale, -math.cos(outer) * scale


def pack_lights(lights, shadows, environment: np.ndarray | None = None) -> bytes:
    """The ``Lights`` block. ``lights``: (Light, world position, direction the
    light travels, world right (its node's +X), mask slot or -1) for up to
    MAX_LIGHTS lights, those with shadow maps first; ``shadows``: (world-to-shadow-clip matrix, Light,
    normal offset) of each shadowed light, in the same order, up to
    MAX_SHADOWS; ``environment``: the 40 floats of
    :func:`~demoengine.render.environment.pack_environment` (zeros without
    one). The lights' kinds are compiled into the program (LIGHT_KIND_CODES)."""
    environment_start = LIGHT_FLOATS * MAX_LIGHTS + 16 * MAX_SHADOWS + 4 * MAX_SHADOWS
    data = np.zeros(environment_start + 40, dtype=np.float32)
    if environment is not None:
        data[environment_start:] = environment
    for i, (light, position, direction, right, mask) in enumerate(lights):
        base = LIGHT_FLOATS * i
        data[base:base + 3] = position
        data[base + 3] = light.range or 0.0
        data[base + 4:base + 7] = direction
        data[base + 8:base + 11] = np.asarray(light.color, dtype=np.float32) * light.intensity
        if light.kind == "spot":
            data[base + 12:base + 14] = spot_scale_offset(light.inner_cone_angle, light.outer_cone_angle)
            data[base + 14] = math.tan(light.outer_cone_angle)
        data[base + 16:base + 19] = right
        data[base + 19] = mask
    matrices = LIGHT_FLOATS * MAX_LIGHTS
    params = matrices + 16 * MAX_SHADOWS
    for i, (matrix, light, normal_offset) in enumerate(shadows):
        data[matrices + 16 * i:matrices + 16 * (i + 1)] = _column_major(matrix)
        s = light.shadow
        data[params + 4 * i:params + 4 * (i + 1)] = (s.samples, s.radius, normal_offset, 0.0)
    return data.tobytes()
