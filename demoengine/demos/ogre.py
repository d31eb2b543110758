"""The Ogre demo: a box-modelled creature drawn as its Catmull-Clark limit
surface, tessellated each frame to the screen (and displaced by its warts),
skinned and animated (breathing, a wave of his right arm, a turn of the
head), standing on a floor under a key light with soft shadows (2048 texels,
8 rotated-Poisson taps) and the ambient occlusion baked on his control
vertices, which the subdivision carries. The camera moves from a wide shot
to a close-up of his face, so the tessellation adapts; ``wireframe`` lays a
wireframe of the same frame over a corner (``inset``) or draws it whole.
``view_at(t)`` is a pure function of time.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..geometry import primitives, textures, transforms
from ..geometry.occlusion import bake_occlusion, rays_available
from ..geometry.subdivision import limit_stencils
from ..geometry.subdivision.tessellation import tessellate
from ..params import Param
from ..render import AmbientOptions, Renderer, View
from ..render.occlusion import bake_occlusion_depth_maps
from ..render.subdivision import control_mesh, surface_tables
from ..scene import Camera, Light, Material, Mesh, Node, Scene, Skin, Texture, TextureRef
from . import ogre_character as character
from .base import TimelineDemo
from .content import (inverse_binds, looking_at, primitive_of, skeleton, sky_dome, smoothstep,
                      subdivision_primitive)

DURATION = 10.0
#: The ground's side (metres, the sky's radius near half of it) and how far one tile of its texture spans.
GROUND_SIZE, GROUND_TILE = 100.0, 2.5
#: Rays (or depth-map directions, without embreex) a control vertex's occlusion is baked with.
OCCLUSION_RAYS = 128
#: How far occlusion looks, metres: the creature's own folds, not the room.
OCCLUSION_DISTANCE = 0.6
#: The wireframe inset's share of the frame's width, its border in pixels, and how many times it enlarges
#: the frame's triangles about his face.
INSET_SHARE, INSET_BORDER, INSET_ZOOM = 0.3, 2, 2.5
WIREFRAME_MODES = ("off", "inset", "full")


class OgreDemo(TimelineDemo):
    """The Ogre on a floor; ``wireframe`` is ``off``, ``inset`` or ``full``."""

    name = "ogre"
    duration = DURATION
    options = (Param("wireframe", "enum", "off", choices=WIREFRAME_MODES, animatable=False,
                     doc="a wireframe of the frame's triangles over a corner, over everything, or none"),)

    def __init__(self, device, *, wireframe: str = "off"):
        self.wireframe = wireframe
        self.scene = Scene(name="ogre")
        cage = character.ogre_cage()
        self.joints = skeleton(self.scene, character.JOINTS)
        joints, weights = character.skin_weights(cage.positions)
        maps = character.skin_maps()
        skin = Material("skin_ogre", {"color": (1.0, 1.0, 1.0), "specular": (0.12, 0.12, 0.1), "shininess": 30.0,
                                      "bump_scale": 0.3, "displacement_scale": 0.006,
                                      "displacement_midlevel": 0.2},
                        {"color_map": Texture(maps["color_map"], name="ogre-color"),
                         "bump_map": Texture(maps["bump_map"], colorspace="linear", name="ogre-bump"),
                         "specular_map": Texture(maps["specular_map"], colorspace="linear", name="ogre-specular"),
                         "displacement_map": Texture(maps["displacement_map"], colorspace="linear",
                                                     name="ogre-warts")}, name="ogre-skin")
        self.body = subdivision_primitive(cage, skin, 3, TEXCOORD_0=character.texture_coordinates(cage.positions),
                                          JOINTS_0=joints.astype(np.uint16), WEIGHTS_0=weights.astype(np.float32))
        self.body.name = "ogre"
        self.body.set_attribute("_OCCLUSION", bake_cage_occlusion(device, self.body))
        self.creature = self.scene.add(Node("ogre", mesh=Mesh([self.body]),
                                            skin=Skin(self.joints, inverse_binds(character.JOINTS))))
        self._add_eyes()
        self._add_tusks()
        self._add_loincloth(cage)
        # Bare ground out to a horizon under a hazy sky, so the floor ends where the land does. The floor
        # only receives: as a caster it stretched the key light's map over all of itself; without it the
        # map fits the ogre. (Said by its material, which scene files keep.)
        floor = primitives.plane((GROUND_SIZE, GROUND_SIZE))
        ground = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.92},
                          {"base_color_map": TextureRef(Texture(textures.earth(512), name="ogre-ground"),
                                                        scale=(GROUND_SIZE / GROUND_TILE,) * 2)},
                          name="floor", cast_shadows=False)
        self.scene.add(Node("floor", mesh=Mesh([primitive_of(floor, ground)])))
        self.scene.add(sky_dome(0.45 * GROUND_SIZE, zenith=(0.16, 0.27, 0.48), horizon=(0.55, 0.6, 0.64),
                                below=(0.2, 0.18, 0.15)))
        key = looking_at("key", (3.0, 5.5, 4.0), (0.0, 1.0, 0.0), light=Light("directional", intensity=3.2,
                                                                              color=(1.0, 0.95, 0.86)))
        key.light.cast_shadows = True
        key.light.shadow = replace(key.light.shadow, map_size=2048, samples=8, radius=2.0)
        self.scene.add(key)
        self.lens = Camera(fov_y=math.radians(38.0), near=0.05, far=60.0)
        self.camera = self.scene.add(Node("camera", camera=self.lens))
        self.view = View(self.scene, self.camera, background=(0.05, 0.06, 0.08), wireframe=wireframe == "full",
                         ambient=AmbientOptions(sky_color=(0.26, 0.3, 0.36), ground_color=(0.12, 0.1, 0.08)))
        self.play(self.record(self._pose))

    # -- building ------------------------------------------------------------------------------
    def _add_eyes(self) -> None:
        """Two eyes under the brow, on the head joint: yellowed whites, dark pupils looking ahead."""
        head = self.joints[character.JOINT["head"]]
        white = Material("pbr", {"base_color": (0.75, 0.7, 0.45, 1.0), "metallic": 0.0, "roughness": 0.25},
                         name="ogre-eye")
        pupil = Material("pbr", {"base_color": (0.03, 0.02, 0.01, 1.0), "metallic": 0.0, "roughness": 0.2},
                         name="ogre-pupil")
        ball, dot = primitives.uv_sphere(0.05, 24, 16), primitives.uv_sphere(0.022, 16, 10)
        for centre in character.EYES:
            eye = Node("eye", translation=_on_head(centre), mesh=Mesh([primitive_of(ball, white)]))
            eye.add(Node("pupil", translation=(0.0, 0.0, 0.036), mesh=Mesh([primitive_of(dot, pupil)])))
            head.add(eye)

    def _add_tusks(self) -> None:
        """Two yellowed tusks from his lower lip, on the head joint: cones bent a little outwards."""
        head = self.joints[character.JOINT["head"]]
        ivory = Material("pbr", {"base_color": (0.78, 0.72, 0.55, 1.0), "metallic": 0.0, "roughness": 0.35},
                         name="ogre-tusk")
        tusk = primitives.lathe([(0.0, 0.0), (0.028, 0.0), (0.026, 0.04), (0.018, 0.09), (0.006, 0.125),
                                 (0.0, 0.13)], 16)
        for root, tip in character.TUSKS:
            axis = np.subtract(tip, root) / np.linalg.norm(np.subtract(tip, root))
            turn = np.cross((0.0, 1.0, 0.0), axis)  # the lathe's +Y onto the root-to-tip direction
            head.add(Node("tusk", translation=_on_head(root), rotation=_quaternion(turn, math.acos(axis[1])),
                          mesh=Mesh([primitive_of(tusk, ivory)])))

    def _add_loincloth(self, cage) -> None:
        """A hide loincloth on a belt, hanging over his belly and thighs (from his once-subdivided cage, near
        his surface), skinned to his joints by the weights his skin has, so it follows his hips and legs."""
        sheet = character.loincloth(cage.subdivided(1).positions)
        hide = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.85},
                        {"base_color_map": Texture(textures.hide(256, belt=character.belt_share()), name="ogre-hide")},
                        name="ogre-loincloth", double_sided=True)
        cloth = primitive_of(sheet, hide)
        joints, weights = character.skin_weights(sheet.positions.astype(np.float64))
        cloth.set_attribute("JOINTS_0", joints.astype(np.uint16))
        cloth.set_attribute("WEIGHTS_0", weights.astype(np.float32))
        self.scene.add(Node("loincloth", mesh=Mesh([cloth]), skin=self.creature.skin))

    # -- posing --------------------------------------------------------------------------------
    def pose(self, time: float) -> None:
        """The skeleton at ``time``: breathing, the wave, the head turn, a sway."""
        joint = {name: self.joints[index] for name, index in character.JOINT.items()}
        breath = math.sin(2 * math.pi * time / 3.2)
        joint["chest"].scale = (1.0 + 0.025 * breath, 1.0 + 0.015 * breath, 1.0 + 0.04 * breath)
        joint["chest"].rotation = _quaternion((1, 0, 0), -0.03 * breath)
        joint["hips"].rotation = _quaternion((0, 0, 1), 0.03 * math.sin(2 * math.pi * time / 5.0))
        # His right arm rises (3-4 s), waves from the elbow (4-6.5 s) and comes down (6.5-7.5 s).
        up = smoothstep(2.6, 3.8, time) * (1 - smoothstep(6.5, 7.6, time))
        wave = smoothstep(3.8, 4.2, time) * (1 - smoothstep(6.2, 6.6, time)) * math.sin(2 * math.pi * 1.3 * time)
        joint["shoulder_R"].rotation = _quaternion((0, 0, 1), -1.15 * up)
        joint["elbow_R"].rotation = _quaternion((0, 0, 1), -(0.9 * up + 0.35 * wave))
        joint["shoulder_L"].rotation = _quaternion((0, 0, 1), -0.12 - 0.02 * breath)
        # The head turns to his left and down (5-8 s), then back.
        turn = smoothstep(4.8, 6.0, time) * (1 - smoothstep(7.8, 9.0, time))
        joint["head"].rotation = _quaternion((0, 1, 0), 0.55 * turn)
        joint["neck"].rotation = _quaternion((1, 0, 0), 0.12 * turn + 0.02 * breath)

    def camera_at(self, time: float) -> np.ndarray:
        """From a wide shot of him and the floor to a close-up of his face."""
        closing = smoothstep(0.5, 8.5, time)
        target = np.array([0.0, 1.15 + 0.75 * closing, 0.0])
        distance = 8.5 * (1 - closing) + 1.25 * closing
        angle = math.radians(18.0 - 26.0 * closing)
        eye = target + distance * np.array([math.sin(angle), 0.12 + 0.06 * (1 - closing), math.cos(angle)])
        return np.linalg.inv(transforms.look_at(eye, target))

    def _pose(self, time: float) -> None:
        """The skeleton and the camera at ``time`` (recorded into the timeline)."""
        self.pose(time)
        self.camera.matrix = self.camera_at(time)

    def render(self, renderer: Renderer, time: float, size: tuple[int, int], *, msaa: int | None = None) -> np.ndarray:
        """The frame, with the wireframe inset in its lower right corner when asked for: the same frame's
        triangles about his face, INSET_ZOOM times larger, where the adaptation shows (drawn that much
        larger with the tessellation's pixel rules scaled alike, so they are this frame's triangles)."""
        frame = super().render(renderer, time, size, msaa=msaa)
        if self.wireframe != "inset":
            return frame
        width = max(16, int(size[0] * INSET_SHARE))
        inset_size = (width, max(16, width * size[1] // size[0]))
        view = self.view_at(time)
        rules = view.tessellation
        larger = (int(size[0] * INSET_ZOOM), int(size[1] * INSET_ZOOM))
        lines = renderer.render_image(replace(view, wireframe=True, msaa=0, tessellation=replace(
            rules, pixels_per_segment=rules.pixels_per_segment * INSET_ZOOM,
            max_error=None if rules.max_error is None else rules.max_error * INSET_ZOOM)), larger)
        inset = _window(lines, self._face_pixel(view, larger), inset_size)
        frame = frame.copy()
        border = INSET_BORDER
        rows, columns = inset.shape[:2]
        top, left = size[1] - rows - 2 * border, size[0] - columns - 2 * border
        frame[top:top + rows + 2 * border, left:left + columns + 2 * border] = (200, 200, 200, 255)
        frame[top + border:top + border + rows, left + border:left + border + columns] = inset
        return frame


    def _face_pixel(self, view, size: tuple[int, int]) -> tuple[float, float]:
        """Where his face is in a frame of ``size`` (column, row from the top): between his eyes, on the
        head joint as it moves."""
        head = self.joints[character.JOINT["head"]]
        face = np.r_[_on_head(np.mean(character.EYES, axis=0)), 1.0]
        world = view.scene.world_matrix(head).astype(np.float64) @ face
        camera = view.camera
        projection = camera.camera.projection_matrix(size[0] / size[1]).astype(np.float64)
        clip = projection @ np.linalg.inv(camera.world_matrix.astype(np.float64)) @ world
        x, y = clip[:2] / clip[3]
        return (x + 1.0) / 2.0 * size[0], (1.0 - y) / 2.0 * size[1]


def _window(image: np.ndarray, centre: tuple[float, float], size: tuple[int, int]) -> np.ndarray:
    """The ``size`` window of ``image`` about ``centre`` (column, row), moved inside the image."""
    rows, columns = image.shape[:2]
    width, height = min(columns, size[0]), min(rows, size[1])
    left = int(np.clip(round(centre[0] - width / 2), 0, columns - width))
    top = int(np.clip(round(centre[1] - height / 2), 0, rows - height))
    return image[top:top + height, left:left + width]


def _on_head(point) -> tuple[float, float, float]:
    """A point of his rest pose (eyes, tusks, the face) as an offset from the head joint, where nodes on it
    sit."""
    return tuple(float(v) for v in np.subtract(point, character.JOINTS[character.JOINT["head"]][2]))


def _quaternion(axis, angle: float) -> tuple[float, float, float, float]:
    return tuple(float(x) for x in transforms.quaternion_from_axis_angle(axis, angle))


def bake_cage_occlusion(device, primitive, rays: int = OCCLUSION_RAYS) -> np.ndarray:
    """Occlusion at each control vertex's limit point (along its limit normal),
    against the limit surface (a fixed level-1 tessellation of it): embreex's
    rays where the ``bake`` extra is installed, else depth maps on the GPU."""
    tables = surface_tables(primitive)
    mesh = tables.tessellation
    positions = np.asarray(primitive.attributes["POSITION"], np.float64)
    limits = limit_stencils(control_mesh(primitive), 0)
    points, _, _, normals = limits.evaluate(positions.astype(np.float32))
    surface = tessellate(mesh, positions, mesh.fixed_levels(1))
    all_points = np.concatenate([points, surface.values[:, :3]])
    all_normals = np.concatenate([normals, surface.normals])
    triangles = surface.indices.astype(np.int64) + len(points)
    if rays_available():
        baked = bake_occlusion(all_points, all_normals, triangles, rays=rays, max_distance=OCCLUSION_DISTANCE)
    else:
        baked = bake_occlusion_depth_maps(device, all_points, all_normals, triangles, directions=rays,
                                          max_distance=OCCLUSION_DISTANCE)
    return baked.occlusion[:len(points)].astype(np.float32)
