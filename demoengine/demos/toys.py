"""The Toys demo: "fun with real-time post-processing". A toy room on a
wooden floor: letter blocks from right before the lens to the far wall,
beach balls, spinning tops, a train running round its track. The camera
creeps along the floor while the focus racks from the nearest block to the
tower of blocks at the back, and the colour grade steps through a colour
shift, black and white and a contrast boost.

Everything is procedural (the textures too) and at toy scale (metres: a
block is 5 cm), so a real lens at f/2.8 gives the strong depth of field a
macro shot has. ``view_at(t)`` is a pure function of time.
"""

from __future__ import annotations

import math

import numpy as np

from ..effects import TECHNIQUES, ColorMatrix, ColorMatrixOptions, DepthOfField, DepthOfFieldOptions
from ..geometry import primitives, transforms
from ..geometry.textures import letter_tile, stripes, wood_planks
from ..params import Param
from ..render import AmbientOptions, ShadowOptions, View
from ..scene import Camera, Light, Material, Node, Scene, ShadowSettings, Texture, TextureRef
from .base import TimelineDemo
from .content import looking_at, mesh_node, smoothstep

DURATION = 10.0
#: The colour sequence: (name, start, end) in seconds; the README shows one frame of each.
COLOR_STEPS = (("neutral", 0.0, 2.5), ("colour shift", 2.5, 5.0), ("black and white", 5.0, 7.5),
               ("contrast", 7.5, DURATION))
#: Seconds a grade takes to blend into the next.
BLEND = 0.4
BLOCK = 0.05  # metres a side
#: The rack focus: from the nearest block to the tower, between these times.
RACK = (2.0, 6.5)
TRACK_CENTRE = np.array([0.16, 0.0, -0.85])
TRACK_RADIUS = 0.24
TRAIN_SPEED = 0.5  # rad/s around the track
TOP_SPIN = 14.0  # rad/s
SKY = (0.55, 0.52, 0.48)


def grade_at(time: float) -> ColorMatrixOptions:
    """The colour grade at ``time``: each step's look, blended over BLEND
    seconds into the next."""
    shift = smoothstep(2.5, 2.5 + BLEND, time) * (1.0 - smoothstep(5.0, 5.0 + BLEND, time))
    grey = smoothstep(5.0, 5.0 + BLEND, time) * (1.0 - smoothstep(7.5, 7.5 + BLEND, time))
    punch = smoothstep(7.5, 7.5 + BLEND, time)
    hue = shift * (1.2 + 0.5 * math.sin(1.5 * (time - 2.5)))
    return ColorMatrixOptions(hue=hue, saturation=1.0 - grey + 0.15 * punch, brightness=1.0 + 0.03 * punch,
                              contrast=1.0 + 0.45 * punch)


def color_step_at(time: float) -> str:
    """The name of the colour step playing at ``time``."""
    for name, start, end in COLOR_STEPS:
        if start <= time < end:
            return name
    return COLOR_STEPS[-1][0] if time >= DURATION else COLOR_STEPS[0][0]


def camera_at(time: float) -> tuple[np.ndarray, np.ndarray]:
    """(eye, target) at ``time``: the camera creeps along the floor and turns towards the tower as the
    focus racks."""
    rack = smoothstep(*RACK, time)
    eye = np.array([-0.02 + 0.05 * smoothstep(0, DURATION, time), 0.095 + 0.015 * math.sin(0.3 * time), 0.03])
    return eye, np.array([0.02 - 0.03 * rack, 0.025, -1.0])


def top_pose(index: int, time: float) -> tuple[tuple, np.ndarray]:
    """(translation, rotation) of spinning top ``index``: spinning, its axis precessing."""
    (x, z), phase, _ = TOPS[index]
    spin = transforms.quaternion_from_axis_angle((0, 1, 0), TOP_SPIN * time + phase)
    tilt = transforms.quaternion_from_axis_angle((math.cos(0.9 * time + phase), 0, math.sin(0.9 * time)),
                                                 0.08 + 0.012 * abs(math.sin(2.1 * time + phase)))
    return ((x + 0.01 * math.sin(0.9 * time + phase), 0.0, z + 0.01 * math.cos(0.9 * time)),
            transforms.quaternion_multiply(tilt, spin))


def car_pose(index: int, time: float) -> tuple[np.ndarray, np.ndarray]:
    """(translation, rotation) of the train's car ``index`` (0 the locomotive) running round its track."""
    angle = TRAIN_SPEED * time - index * 0.42
    position = TRACK_CENTRE + TRACK_RADIUS * np.array([math.cos(angle), 0.0, math.sin(angle)])
    # cars run along the tangent (-sin, 0, cos); their local +X is forward
    return position + (0.0, 0.012, 0.0), transforms.quaternion_from_axis_angle((0, 1, 0), -angle - math.pi / 2)


def ball_pose(time: float) -> tuple[tuple, np.ndarray]:
    """(translation, rotation) of the second beach ball, rolling to and fro."""
    radius, (x, y, z), _ = BALLS[1]
    roll = 0.03 * math.sin(0.6 * time)  # metres to the left; rolling, it turns by roll / radius
    return (x - roll, y, z), transforms.quaternion_from_axis_angle((0, 0, 1), roll / radius)


def _block_mesh() -> primitives.MeshData:
    """A cube whose six faces each show one tile of a 3 x 2 atlas."""
    cube = primitives.box((BLOCK, BLOCK, BLOCK))
    face = np.arange(cube.vertex_count) // 4
    uv = cube.texcoords.astype(np.float64)
    texcoords = np.stack([(face % 3 + uv[:, 0]) / 3.0, (face // 3 + uv[:, 1]) / 2.0], -1)
    return primitives.MeshData(cube.positions, cube.normals, texcoords.astype(np.float32), cube.indices)


def _block_material(letters: str, color, name: str) -> Material:
    tiles = [letter_tile(ch, background=color) for ch in letters]
    atlas = np.concatenate([np.concatenate(tiles[:3], axis=1), np.concatenate(tiles[3:], axis=1)], axis=0)
    return Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.05, 0.05, 0.05),
                                    "shininess": 40.0},
                    {"diffuse_map": TextureRef(Texture(atlas, colorspace="srgb", name=f"{name} letters"))},
                    name=name)


#: Blocks: letters on the six faces (+X, -X, +Y, -Y, +Z towards the camera, -Z), paint colour
#: (sRGB), position on the floor (x, z), stack level, turn about +Y (radians).
BLOCKS = (
    ("AQZRBK", (200, 40, 40), (-0.075, -0.20), 0, 0.35),    # the one right before the lens
    ("BCXMEF", (40, 110, 200), (-0.16, -0.42), 0, -0.2),
    ("DUVWHN", (240, 180, 30), (-0.10, -0.44), 0, 0.5),
    ("EGJLPI", (60, 160, 70), (-0.13, -0.43), 1, 0.1),
    ("DCEFSG", (200, 40, 40), (-0.02, -1.35), 0, 0.05),     # the tower at the back: T O Y S down its front
    ("QRUVYW", (40, 110, 200), (-0.02, -1.35), 1, -0.15),
    ("ABXZOL", (240, 180, 30), (-0.02, -1.35), 2, 0.2),
    ("MNPKTJ", (60, 160, 70), (-0.02, -1.35), 3, -0.05),
    ("HIJKMN", (200, 40, 40), (0.30, -1.75), 0, 0.6),
    ("WBDFHJ", (240, 180, 30), (0.36, -1.68), 0, -0.4),
)


#: Beach balls: radius, resting position, stripe colours (sRGB). The second rolls to and fro.
BALLS = ((0.045, (-0.36, 0.045, -1.0), ((220, 40, 40), (250, 250, 245), (40, 90, 220), (250, 210, 40))),
         (0.07, (0.45, 0.07, -1.5), ((40, 160, 80), (250, 250, 245), (230, 120, 30), (250, 250, 245))))
#: Spinning tops: where each spins (x, z), its phase, its two stripe colours (sRGB).
TOPS = (((-0.24, -0.62), 0.0, ((220, 40, 40), (250, 210, 40))),
        ((0.30, -0.50), 1.7, ((40, 90, 220), (250, 250, 245))),
        ((-0.48, -1.15), 3.1, ((120, 50, 160), (250, 210, 40))))


def _top_mesh() -> primitives.MeshData:
    """A spinning top: a point, a wide crown, a stem (5 cm across)."""
    return primitives.lathe([(0.0, 0.0), (0.004, 0.002), (0.018, 0.014), (0.026, 0.026), (0.026, 0.026),
                             (0.026, 0.031), (0.026, 0.031), (0.006, 0.036), (0.004, 0.036), (0.004, 0.036),
                             (0.004, 0.058), (0.004, 0.058), (0.0, 0.058)], 48)


class ToysDemo(TimelineDemo):
    """The toy room, its camera move, rack focus and colour sequence.

    ``technique`` is the depth-of-field technique (one of
    :data:`~demoengine.effects.dof.TECHNIQUES`); ``dof`` and ``grade`` are
    the post passes, whose options may be changed between frames.
    """

    name = "toys"
    duration = DURATION
    options = (Param("technique", "enum", "gather", choices=TECHNIQUES, animatable=False,
                     doc="the depth-of-field technique (ground_truth: the lens's many views, for final frames)"),)

    def __init__(self, device, *, technique: str = "gather"):
        self.scene = Scene(name="toys")
        self._build_room()
        self._build_blocks()
        self._build_balls()
        self._build_tops()
        self._build_train()
        self.lens = Camera(fov_y=math.radians(42.0), near=0.02, far=8.0, f_number=2.8, focus_distance=0.2,
                           name="lens")
        self.camera = self.scene.add(Node("camera", camera=self.lens))
        self.dof = DepthOfField(device, DepthOfFieldOptions(technique=technique, max_coc=0.035))
        self.grade = ColorMatrix(device)
        self.post = [self.dof, self.grade]
        self.view = View(self.scene, self.camera, background=SKY, ambient=AmbientOptions((0.42, 0.40, 0.38),
                                                                                       (0.20, 0.14, 0.09)),
                         shadows=ShadowOptions(distance=3.0), post=self.post)
        self.play(self.record(self._pose))

    # -- the timeline ------------------------------------------------------------------
    def _pose(self, time: float) -> None:
        """Everything that moves, set from its function of time: the toys' motion, the camera's creep,
        the rack focus and the colour steps (recorded into the demo's timeline)."""
        for index, top in enumerate(self.tops):
            top.translation, top.rotation = top_pose(index, time)
        for index, car in enumerate(self.cars):
            car.translation, car.rotation = car_pose(index, time)
        self.balls[1].translation, self.balls[1].rotation = ball_pose(time)
        eye, target = camera_at(time)
        self.camera.matrix = np.linalg.inv(transforms.look_at(eye, target))
        rack = smoothstep(*RACK, time)
        near_distance, far_distance = (self.focus_depth(i, eye, target) for i in (0, 5))
        # focus moves evenly in dioptres, as a focus puller's ring does
        self.lens.focus_distance = 1.0 / ((1 - rack) / near_distance + rack / far_distance)
        grade = grade_at(time)
        for option in ("hue", "saturation", "brightness", "contrast"):
            setattr(self.grade.options, option, getattr(grade, option))

    def focus_depth(self, block: int, eye, target) -> float:
        """Depth along the view axis of a block's face towards the camera: the
        focus plane is a plane, so focusing on a point means on its depth."""
        forward = (target - eye) / np.linalg.norm(target - eye)
        face = self.blocks[block].translation + (0.0, 0.0, BLOCK / 2)
        return float(np.dot(face - eye, forward))

    # -- content -----------------------------------------------------------------------
    def _build_room(self) -> None:
        floor = Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.06, 0.06, 0.06),
                                         "shininess": 60.0},
                         {"diffuse_map": TextureRef(Texture(wood_planks(512, 4), colorspace="srgb", name="planks"),
                                                    scale=(3.0, 6.0))}, name="floor")
        self.scene.add(mesh_node("floor", primitives.plane((4.0, 4.0)), floor, translation=(0.0, 0.0, -1.0)))
        paper = stripes(256, ((235, 215, 190), (225, 200, 175), (235, 215, 190), (200, 205, 215)))
        wall = Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.01, 0.01, 0.01)},
                        {"diffuse_map": TextureRef(Texture(paper, colorspace="srgb", name="wallpaper"),
                                                   scale=(12.0, 1.0))}, name="wall")
        upright = transforms.rotation((1, 0, 0), math.pi / 2)
        self.scene.add(mesh_node("back wall", primitives.plane((4.0, 1.5)), wall,
                                 matrix=transforms.translation((0.0, 0.75, -2.4)) @ upright))
        self.scene.add(mesh_node("side wall", primitives.plane((4.0, 1.5)), wall,
                                 matrix=transforms.translation((-1.1, 0.75, -1.0)) @
                                 transforms.rotation((0, 1, 0), math.pi / 2) @ upright))
        sun = Light("directional", color=(1.0, 0.93, 0.82), intensity=3.2, cast_shadows=True,
                    shadow=ShadowSettings(map_size=2048, samples=12, radius=2.5))
        self.scene.add(looking_at("window light", (1.4, 2.2, 0.6), (0.0, 0.0, -1.0), light=sun))

    def _build_blocks(self) -> None:
        mesh = _block_mesh()
        self.blocks = []
        for i, (letters, color, (x, z), level, turn) in enumerate(BLOCKS):
            node = mesh_node(f"block {letters[0]}", mesh, _block_material(letters, color, f"block {i}"),
                             translation=(x, BLOCK * (level + 0.5), z),
                             rotation=transforms.quaternion_from_axis_angle((0, 1, 0), turn))
            self.blocks.append(self.scene.add(node))

    def _build_balls(self) -> None:
        self.balls = []
        for i, (radius, position, colors) in enumerate(BALLS):
            material = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.35},
                                {"base_color_map": TextureRef(Texture(stripes(256, colors), colorspace="srgb",
                                                                      name=f"ball {i}"))}, name=f"ball {i}")
            self.balls.append(self.scene.add(mesh_node(f"ball {i}", primitives.uv_sphere(radius, 48, 24), material,
                                                       translation=position)))

    def _build_tops(self) -> None:
        mesh = _top_mesh()
        self.tops = []
        for i, (_, _, colors) in enumerate(TOPS):
            material = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.25},
                                {"base_color_map": TextureRef(Texture(stripes(64, colors * 4), colorspace="srgb",
                                                                      name=f"top {i}"))}, name=f"top {i}")
            self.tops.append(self.scene.add(mesh_node(f"top {i}", mesh, material, scale=(1.5, 1.5, 1.5))))

    def _build_train(self) -> None:
        metal = Material("pbr", {"base_color": (0.35, 0.35, 0.38, 1.0), "metallic": 1.0, "roughness": 0.4},
                         name="rail")
        wood = Material("blinn_phong", {"diffuse": (0.35, 0.22, 0.12), "specular": (0.02, 0.02, 0.02)},
                        name="sleeper")
        for offset in (-0.012, 0.012):
            r, w, h = TRACK_RADIUS + offset, 0.0018, 0.005
            ring = primitives.lathe([(r - w, 0), (r + w, 0), (r + w, 0), (r + w, h), (r + w, h), (r - w, h),
                                     (r - w, h), (r - w, 0)], 96)
            self.scene.add(mesh_node(f"rail {offset:+.3f}", ring, metal, translation=TRACK_CENTRE + (0, 0.003, 0)))
        sleeper = primitives.box((0.036, 0.004, 0.008))
        for k in range(36):
            angle = 2 * math.pi * k / 36
            self.scene.add(mesh_node(
                f"sleeper {k}", sleeper, wood,
                translation=TRACK_CENTRE + TRACK_RADIUS * np.array([math.cos(angle), 0, math.sin(angle)]) + (0, 0.002, 0),
                rotation=transforms.quaternion_from_axis_angle((0, 1, 0), -angle)))
        self.cars = [self.scene.add(self._locomotive())] + [
            self.scene.add(self._wagon(i, color)) for i, color in enumerate(((0.1, 0.35, 0.8), (0.15, 0.55, 0.2)))]

    @staticmethod
    def _paint(color, name: str, metallic: float = 0.0) -> Material:
        return Material("pbr", {"base_color": (*color, 1.0), "metallic": metallic, "roughness": 0.3}, name=name)

    def _wheels(self, car: Node, length: float) -> None:
        wheel = primitives.cylinder(0.008, 0.004, 24)
        black = self._paint((0.05, 0.05, 0.05), "wheel", metallic=0.5)
        sideways = transforms.rotation((1, 0, 0), math.pi / 2)
        for x in (-length * 0.3, length * 0.3):
            for z in (-0.013, 0.013):
                car.add(mesh_node("wheel", wheel, black, matrix=transforms.translation((x, 0.0, z)) @ sideways))

    def _locomotive(self) -> Node:
        loco = Node("locomotive")
        red = self._paint((0.75, 0.08, 0.06), "locomotive")
        dark = self._paint((0.08, 0.08, 0.1), "boiler", metallic=0.6)
        along = transforms.rotation((0, 0, 1), math.pi / 2)
        loco.add(mesh_node("chassis", primitives.box((0.075, 0.01, 0.03)), red, translation=(0.0, 0.008, 0.0)))
        loco.add(mesh_node("boiler", primitives.cylinder(0.011, 0.05, 32), dark,
                           matrix=transforms.translation((0.012, 0.024, 0.0)) @ along))
        loco.add(mesh_node("cab", primitives.box((0.025, 0.032, 0.03)), red, translation=(-0.025, 0.029, 0.0)))
        loco.add(mesh_node("chimney", primitives.cylinder(0.004, 0.014, 16), dark, translation=(0.028, 0.04, 0.0)))
        self._wheels(loco, 0.075)
        return loco

    def _wagon(self, index: int, color) -> Node:
        wagon = Node(f"wagon {index}")
        wagon.add(mesh_node("body", primitives.box((0.06, 0.026, 0.028)), self._paint(color, f"wagon {index}"),
                            translation=(0.0, 0.019, 0.0)))
        self._wheels(wagon, 0.06)
        return wagon
