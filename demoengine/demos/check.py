"""The check scene: a textured, lit cube and sphere over a plane, with a
shadow, drawn through the gpu layer alone. It is the quickest way to see that
a machine can render: ``demoengine render check -o check.png``.

Passes: a depth-only shadow map from a directional light (orthographic,
fitted to the scene's bounding sphere), a multisampled linear-HDR lit pass
with percentage-closer filtered shadows, and an encode pass to 8-bit sRGB.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..geometry import primitives, transforms
from ..geometry.textures import checkerboard
from ..gpu import (Buffer, Device, FullscreenPass, PipelineState, RenderTarget, Texture2D, VertexArray,
                   VertexBinding)

#: Direction towards the light (normalized when used).
LIGHT_DIRECTION = np.array([-0.55, 1.0, -0.45])
CAMERA_EYE = np.array([3.4, 2.6, 4.4])
CAMERA_TARGET = np.array([0.0, 0.45, 0.0])
CAMERA_FOV_Y = np.radians(40.0)
NEAR, FAR = 0.1, 30.0
#: Linear RGB of the background and the upper hemisphere's ambient light.
SKY_COLOR = (0.32, 0.36, 0.45)


@dataclass(frozen=True)
class CheckObject:
    """One object of the check scene: its mesh, model matrix and look."""

    name: str
    mesh: primitives.MeshData
    model: np.ndarray
    tint: tuple[float, float, float]
    uv_scale: tuple[float, float]
    specular: float
    shininess: float


def check_objects() -> list[CheckObject]:
    """The scene's content, in world space (metres, +Y up)."""
    cube_model = transforms.translation((-0.75, 0.5, 0.1)) @ transforms.rotation((0, 1, 0), np.radians(30))
    return [
        CheckObject("floor", primitives.plane((8.0, 8.0)), np.eye(4, dtype=np.float32),
                    (0.85, 0.85, 0.85), (8.0, 8.0), 0.05, 16.0),
        CheckObject("cube", primitives.box((1.0, 1.0, 1.0)), cube_model, (1.0, 0.55, 0.25), (2.0, 2.0),
                    0.25, 32.0),
        CheckObject("sphere", primitives.uv_sphere(0.6, 48, 24), transforms.translation((1.0, 0.6, 0.35)),
                    (0.3, 0.55, 1.0), (8.0, 4.0), 0.6, 64.0),
    ]


def camera_matrices(aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """(view, projection) of the check scene's camera."""
    return (transforms.look_at(CAMERA_EYE, CAMERA_TARGET),
            transforms.perspective(CAMERA_FOV_Y, aspect, NEAR, FAR))


def light_view_projection(center=(0.0, 0.5, 0.0), radius: float = 3.0) -> np.ndarray:
    """The shadow map's orthographic view-projection: a box around the sphere
    of ``radius`` about ``center`` that holds every shadow caster and the
    floor in view, seen along the light."""
    to_light = LIGHT_DIRECTION / np.linalg.norm(LIGHT_DIRECTION)
    center = np.asarray(center, dtype=np.float64)
    distance = 3.0 * radius
    view = transforms.look_at(center + to_light * distance, center, up=(0.0, 0.0, -1.0))
    projection = transforms.orthographic(-radius, radius, -radius, radius, distance - radius * 1.5,
                                         distance + radius * 1.5)
    return projection @ view


class CheckScene:
    """The check scene's GPU resources on one device; :meth:`render` draws a frame."""

    SHADOW_MAP_SIZE = 1024

    def __init__(self, device: Device, *, shadow_samples: int = 8, shadow_radius: float = 2.0,
                 msaa: int = 4):
        self.device = device
        self.shadow_radius = shadow_radius
        self.msaa = min(msaa, device.capabilities.max_samples)
        self.lit = device.programs.get(vertex="check/scene.vert.glsl", fragment="check/scene.frag.glsl",
                                       defines={"SHADOW_SAMPLES": int(shadow_samples)})
        self.depth = device.programs.get(vertex="check/depth.vert.glsl")
        self.encode = FullscreenPass(device, "post/encode_srgb.frag.glsl")
        texels = checkerboard(256, 8)
        self.albedo = Texture2D.from_array(device, texels, srgb=True, mipmaps=True)
        self.albedo.set_sampling(anisotropy=8.0)
        self.objects = check_objects()
        self._draws = [self._upload(obj) for obj in self.objects]
        self.shadow_target = RenderTarget(device, (self.SHADOW_MAP_SIZE,) * 2, color=(), depth="depth24",
                                          label="check.shadow")
        self.shadow_target.depth_texture.set_sampling(compare="<=", mipmap=None, wrap="clamp")
        self.shadow_state = PipelineState(cull="back", polygon_offset=(1.5, 3.0))
        self.lit_state = PipelineState()

    def _upload(self, obj: CheckObject):
        mesh = obj.mesh
        vertices = np.concatenate([mesh.positions, mesh.normals, mesh.texcoords], axis=1)
        vertex_buffer = Buffer(self.device, vertices)
        index_buffer = Buffer(self.device, mesh.indices)
        layout = [("in_position", "3f"), ("in_normal", "3f"), ("in_texcoord", "2f")]
        binding = VertexBinding(vertex_buffer, layout)
        lit = VertexArray(self.device, self.lit, [binding], index_buffer)
        depth = VertexArray(self.device, self.depth, [binding], index_buffer)
        return obj, lit, depth, (vertex_buffer, index_buffer)

    def render(self, size: tuple[int, int] = (256, 256)) -> np.ndarray:
        """Draw one frame; return it as (rows, columns, 4) uint8 sRGB, top row first."""
        width, height = int(size[0]), int(size[1])
        limit = self.device.capabilities.max_texture_size
        if not (1 <= width <= limit and 1 <= height <= limit):
            raise ConfigError(f"image size {width}x{height} is outside 1..{limit}",
                              hint="the device's largest texture size bounds the image")
        state = self.device.state
        light_vp = light_view_projection()

        self.shadow_target.clear(depth=1.0)
        state.apply(self.shadow_state)
        self.depth.set("u_light_view_projection", light_vp)
        for obj, _, depth, _ in self._draws:
            self.depth.set("u_model", obj.model)
            depth.draw()

        hdr = RenderTarget(self.device, (width, height), color=("rgba16f",), depth="depth24",
                           samples=self.msaa, label="check.hdr")
        output = RenderTarget(self.device, (width, height), color=("rgba8",), depth=None, label="check.out")
        try:
            hdr.clear(color=(*SKY_COLOR, 1.0))
            state.apply(self.lit_state)
            view, projection = camera_matrices(width / height)
            lit = self.lit
            lit.update({
                "u_view_projection": projection @ view,
                "u_light_view_projection": light_vp,
                "u_light_direction": tuple(LIGHT_DIRECTION / np.linalg.norm(LIGHT_DIRECTION)),
                "u_light_color": (2.6, 2.45, 2.2),
                "u_sky_color": SKY_COLOR,
                "u_ground_color": (0.12, 0.11, 0.10),
                "u_camera_position": tuple(CAMERA_EYE),
                "u_shadow_radius": self.shadow_radius,
                "u_normal_bias": 0.02,
            })
            lit.bind_texture("u_albedo", self.albedo)
            lit.bind_texture("u_shadow_map", self.shadow_target.depth_texture)
            for obj, vertex_array, _, _ in self._draws:
                lit.update({"u_model": obj.model, "u_normal_matrix": transforms.normal_matrix(obj.model),
                            "u_tint": obj.tint, "u_uv_scale": obj.uv_scale, "u_specular": obj.specular,
                            "u_shininess": obj.shininess})
                vertex_array.draw()
            hdr.resolve()
            self.encode.draw(output, textures={"u_color": hdr.color_textures[0]}, params={"u_exposure": 1.0})
            return output.read()
        finally:
            hdr.release()
            output.release()

    def release(self) -> None:
        """Free the scene's GPU resources."""
        for _, lit, depth, buffers in self._draws:
            lit.release()
            depth.release()
            for buffer in buffers:
                buffer.release()
        self.encode.release()
        self.albedo.release()
        self.shadow_target.release()
