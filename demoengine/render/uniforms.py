"""The per-pass and per-frame uniform blocks, ``Frame`` and ``Lights``:
declared once here (render/blocks.py makes their GLSL, which
``shaders/render/frame.glsl`` and ``lights.glsl`` include, and packs them),
with the limits they are sized by."""

from __future__ import annotations

import math

import numpy as np

from .blocks import Field, Struct, UniformBlock

#: Lights one frame can hold, and shadow maps among them (the Lights block is sized by them, and its
#: GLSL gets them as defines).
MAX_LIGHTS = 8
MAX_SHADOWS = 4

#: Each light kind's number in the LIGHT_KINDS define of a program variant.
LIGHT_KIND_CODES = {"directional": 0, "point": 1, "spot": 2}

FRAME_BLOCK = UniformBlock("Frame", (
    Field("u_view", "mat4"), Field("u_projection", "mat4"), Field("u_view_projection", "mat4"),
    Field("u_camera", "vec4", doc="xyz: camera position (world); w: exposure"),
    Field("u_sky_color", "vec4", doc="rgb: ambient radiance from above"),
    Field("u_ground_color", "vec4", doc="rgb: ambient radiance from below"),
    Field("u_frame", "vec4", doc="x: time (s); y, z: viewport size (pixels)")),
    doc="per-pass data: the camera's, or in a shadow pass the light's view-projection",
    include="generated/frame_block.glsl")

LIGHT_STRUCT = Struct("Light", (
    Field("position_range", "vec4", doc="xyz: world position; w: range (0: infinite)"),
    Field("direction", "vec4", doc="xyz: direction the light travels"),
    Field("color", "vec4", doc="rgb: colour * intensity (lux or candela)"),
    Field("spot", "vec4", doc="x, y: cone scale and offset; z: tan of the outer cone"),
    Field("mask", "vec4", doc="xyz: the light's right (its node's +X); w: its mask's slot, or -1")))

LIGHTS_BLOCK = UniformBlock("Lights", (
    Field("u_lights", "Light", "MAX_LIGHTS"),
    Field("u_shadow_matrices", "mat4", "MAX_SHADOWS", doc="world to shadow clip space"),
    Field("u_shadow_params", "vec4", "MAX_SHADOWS", doc="x: samples; y: radius (texels); z: normal offset"),
    Field("u_env_sh", "vec4", 9, doc="the environment's diffuse polynomial (render/environment.glsl)"),
    Field("u_env_params", "vec4", doc="x: intensity; y: last specular level; z, w: cos, sin of the turn")),
    structs=(LIGHT_STRUCT,), limits={"MAX_LIGHTS": MAX_LIGHTS, "MAX_SHADOWS": MAX_SHADOWS},
    doc="the frame's punctual lights, shadow maps and environment", include="generated/lights_block.glsl")


def pack_frame(view: np.ndarray, projection: np.ndarray, camera_position, exposure: float,
               sky_color, ground_color, time: float, viewport_size) -> bytes:
    """The ``Frame`` block: view, projection and their product; camera position
    and exposure; the ambient hemisphere; time and viewport size."""
    return FRAME_BLOCK.pack(
        u_view=view, u_projection=projection,
        u_view_projection=np.asarray(projection, np.float64) @ np.asarray(view, np.float64),
        u_camera=(*np.asarray(camera_position, np.float64)[:3], exposure), u_sky_color=(*sky_color, 0.0),
        u_ground_color=(*ground_color, 0.0), u_frame=(time, viewport_size[0], viewport_size[1], 0.0))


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
    count = len(lights)
    rows = {name: np.zeros((count, 4), np.float32) for name in ("position_range", "direction", "color", "spot",
                                                                  "mask")}
    for i, (light, position, direction, right, mask) in enumerate(lights):
        rows["position_range"][i] = (*position, light.range or 0.0)
        rows["direction"][i, :3] = direction
        rows["color"][i, :3] = np.asarray(light.color, dtype=np.float32) * light.intensity
        if light.kind == "spot":
            rows["spot"][i, :3] = (*spot_scale_offset(light.inner_cone_angle, light.outer_cone_angle),
                                   math.tan(light.outer_cone_angle))
        rows["mask"][i] = (*right, mask)
    values = {"u_lights": rows}
    if shadows:
        values["u_shadow_matrices"] = np.stack([matrix for matrix, _, _ in shadows])
        values["u_shadow_params"] = [(light.shadow.samples, light.shadow.radius, offset, 0.0)
                                     for _, light, offset in shadows]
    if environment is not None:
        environment = np.asarray(environment, np.float32).reshape(10, 4)
        values.update(u_env_sh=environment[:9], u_env_params=environment[9])
    return LIGHTS_BLOCK.pack(**values)
