"""The engine's uniform blocks besides a surface's ``SurfaceParams``: per
pass ``Frame``, per frame ``Lights``, per batch ``Instances`` and per
deformed group ``Deform``, declared once here (render/blocks.py makes
their GLSL, which ``shaders/render/frame.glsl``, ``lights.glsl``,
``instances.glsl`` and ``deform.glsl`` include, and packs them), with the
limits they are sized by: fixed ones, and those each program variant sets
(render/variants.py's defines)."""

from __future__ import annotations

import functools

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


INSTANCE_STRUCT = Struct("Instance", (
    Field("model", "mat4"),
    Field("normal_matrix", "mat3", doc="made on the CPU, once per moved node"),
    Field("params", "vec4", "INSTANCE_SLOTS", doc="per-instance surface parameters (render/layout.py)",
          when="INSTANCE_SLOTS")))

INSTANCES_BLOCK = UniformBlock("Instances", (Field("u_instances", "Instance", "INSTANCE_CAPACITY"),),
                               structs=(INSTANCE_STRUCT,), variable={"INSTANCE_CAPACITY": 256, "INSTANCE_SLOTS": 0},
                               doc="the instances of one draw, a range of the pass's instance buffer",
                               include="generated/instances_block.glsl")

#: Bytes of one instance before its parameters: its model and normal matrices.
INSTANCE_BASE_BYTES = INSTANCES_BLOCK.sized(INSTANCE_CAPACITY=1).struct_size("Instance")

DEFORM_BLOCK = UniformBlock("Deform", (
    Field("u_deform", "ivec4", doc="x: active targets; y: the skin's first texel in u_joints"),
    Field("u_morph", "vec4", "MORPH_PAIRS", doc="(target, weight, target, weight)", when="MORPH_PAIRS")),
    variable={"MORPH_PAIRS": 0}, doc="one deformed group's active morph targets and first joint",
    include="generated/deform_block.glsl")


@functools.lru_cache(maxsize=None)
def instance_bytes(slots: int) -> int:
    """Bytes of one instance carrying ``slots`` vec4s of per-instance parameters (its array stride);
    remembered: a regrouping draw list asks for each group's every frame."""
    return INSTANCES_BLOCK.sized(INSTANCE_CAPACITY=1, INSTANCE_SLOTS=slots).struct_size("Instance")


def pack_deform(pairs: np.ndarray, first_texel: int, morph_targets: int) -> bytes:
    """One group's ``Deform`` block: its active morph targets as (target, weight) pairs (P, 2), where its
    skin's joints start in the frame's joint texture (a texel index), and room for ``morph_targets``
    pairs (an even count, as its variant declares the block)."""
    block = DEFORM_BLOCK.sized(MORPH_PAIRS=morph_targets // 2)
    values = {"u_deform": (len(pairs), first_texel, 0, 0)}
    if morph_targets:
        body = np.zeros(2 * morph_targets, dtype=np.float32)
        body[:np.size(pairs)] = np.asarray(pairs, dtype=np.float32).reshape(-1)
        values["u_morph"] = body.reshape(-1, 4)
    return block.pack(**values)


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
