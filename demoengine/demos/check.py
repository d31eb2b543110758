"""The check scene: a textured, lit cube and sphere over a plane, with a
shadow. It is the quickest way to see that a machine can render:
``demoengine render check -o check.png``.

It is a scene graph drawn by the renderer: Blinn-Phong floor and cube with a
checker texture, a glTF metallic-roughness sphere, one directional light
casting a percentage-closer filtered shadow, a sky-and-ground ambient.
"""

from __future__ import annotations

import numpy as np

from ..geometry import primitives, transforms
from ..geometry.textures import checkerboard
from ..render import AmbientOptions, Renderer, View
from ..scene import Camera, Light, Material, Node, Scene, ShadowSettings, Texture, TextureRef
from .base import Demo
from .content import looking_at, mesh_node

#: Direction towards the light (normalized when used).
LIGHT_DIRECTION = np.array([-0.55, 1.0, -0.45])
LIGHT_ILLUMINANCE = 8.0  # lux: Lambert white under it at normal incidence reflects 8 / pi
CAMERA_EYE = np.array([3.4, 2.6, 4.4])
CAMERA_TARGET = np.array([0.0, 0.45, 0.0])
CAMERA_FOV_Y = np.radians(40.0)
NEAR, FAR = 0.1, 30.0
#: Linear RGB of the background and the upper hemisphere's ambient light.
SKY_COLOR = (0.32, 0.36, 0.45)
GROUND_COLOR = (0.12, 0.11, 0.10)
CUBE_MODEL = transforms.translation((-0.75, 0.5, 0.1)) @ transforms.rotation((0, 1, 0), np.radians(30))
SPHERE_CENTRE = np.array([1.0, 0.6, 0.35])


def check_scene(*, shadow_radius: float = 2.0, shadow_samples: int = 8) -> tuple[Scene, Node]:
    """The check scene and its camera node."""
    checker = Texture(checkerboard(256, 8), colorspace="srgb", name="checker")
    floor = Material("blinn_phong", {"diffuse": (0.85, 0.85, 0.85), "specular": (0.03, 0.03, 0.03),
                                     "shininess": 16.0},
                     {"diffuse_map": TextureRef(checker, scale=(8.0, 8.0))}, name="floor")
    cube = Material("blinn_phong", {"diffuse": (1.0, 0.55, 0.25), "specular": (0.08, 0.08, 0.08),
                                    "shininess": 32.0},
                    {"diffuse_map": TextureRef(checker, scale=(2.0, 2.0))}, name="cube")
    sphere = Material("pbr", {"base_color": (0.3, 0.55, 1.0, 1.0), "metallic": 0.0, "roughness": 0.35},
                      {"base_color_map": TextureRef(checker, scale=(8.0, 4.0))}, name="sphere")
    to_light = LIGHT_DIRECTION / np.linalg.norm(LIGHT_DIRECTION)
    sun = Light("directional", color=(1.0, 0.94, 0.85), intensity=LIGHT_ILLUMINANCE, cast_shadows=True,
                shadow=ShadowSettings(map_size=1024, samples=shadow_samples, radius=shadow_radius))
    camera = Camera(fov_y=CAMERA_FOV_Y, near=NEAR, far=FAR)
    scene = Scene(name="check")
    scene.add(mesh_node("floor", primitives.plane((8.0, 8.0)), floor))
    scene.add(mesh_node("cube", primitives.box(), cube, matrix=CUBE_MODEL))
    scene.add(mesh_node("sphere", primitives.uv_sphere(0.6, 48, 24), sphere, translation=SPHERE_CENTRE))
    scene.add(looking_at("sun", to_light * 10.0, (0, 0, 0), light=sun))
    camera_node = scene.add(looking_at("camera", CAMERA_EYE, CAMERA_TARGET, camera=camera))
    return scene, camera_node


def check_view(scene: Scene, camera: Node) -> View:
    """The view the check scene is drawn with."""
    return View(scene, camera, background=SKY_COLOR, ambient=AmbientOptions(SKY_COLOR, GROUND_COLOR))


def camera_matrices(aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """(view, projection) of the check scene's camera, for tests that predict pixels."""
    return (transforms.look_at(CAMERA_EYE, CAMERA_TARGET),
            transforms.perspective(CAMERA_FOV_Y, aspect, NEAR, FAR))


def render_check(renderer: Renderer, size: tuple[int, int] = (256, 256), **scene_options) -> np.ndarray:
    """Draw the check scene; (rows, columns, 4) uint8 sRGB, top row first."""
    scene, camera = check_scene(**scene_options)
    return renderer.render_image(check_view(scene, camera), size)


class CheckDemo(Demo):
    """The check scene as a demo: nothing moves, so every time gives the same frame."""

    name = "check"
    duration = 1.0
    size = (512, 512)

    def __init__(self, device=None):
        self.scene, self.camera = check_scene()
        self.view = check_view(self.scene, self.camera)

    def view_at(self, time: float) -> View:
        """The check view (the same at every time)."""
        self.view.time = float(time)
        return self.view
