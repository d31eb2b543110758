"""The Time Machine demo: a pickup truck aging from new to about sixty
years old (``age`` = 60 x t / duration, every aging material's one animated
input): its paint's lacquer shifts colour, bleaches, bubbles and rusts; the
bed's planks fade and crack; the chrome dims with dust, rusts and comes to
reflect an older, blurred world; the headlights fog. A slow orbit under a
spotlight with soft shadows and a projected mask. ``view_at(t)`` is a pure
function of time."""

from __future__ import annotations

import math

import numpy as np

from ..geometry import primitives, textures, transforms
from ..geometry.textures import value_noise
from ..lookup import rust_table_params, specular_table
from ..render import AmbientOptions, View
from ..scene import Camera, Light, Material, Mesh, Node, Scene, Texture, TextureRef, TextureSampler
from . import timemachine_truck as truck
from .base import TimelineDemo
from .content import looking_at, primitive_of

DURATION = 12.0
#: The garage floor's side (and its walls' length) in metres, and how far behind the truck the walls stand.
GARAGE_SIZE, GARAGE_WALL = 48.0, 6.0
#: The materials that age (every one but the tyres' rubber), and those whose rust reads the truck's rust
#: atlas (timemachine_truck.atlas_texcoords, TEXCOORD_1).
AGING = ("paint", "wood", "chrome", "glass", "window")
ATLASED = ("paint", "chrome")
CLAMP = TextureSampler(wrap_s="clamp", wrap_t="clamp")
#: A lookup table's sampler: read as the function it holds, never minified (the faux BRDF's table is
#: mip-mapped, CLAMP: its coarser levels are the seed's anti-aliasing at grazing angles).
TABLE = TextureSampler(mipmaps=False, wrap_s="clamp", wrap_t="clamp")


#: The paint's maps' tilings, its texture coordinates running in metres: oxidation and bubbles a tile
#: each 2 m, the rust's grain a tile each 30 cm.
PAINT_TILE, GRAIN_TILE = (0.5, 0.5), (1 / 0.3, 1 / 0.3)


def age_at(time: float) -> float:
    """The truck's age in years at demo time ``time``."""
    return truck.YEARS * min(max(time / DURATION, 0.0), 1.0)


def _map(array: np.ndarray, *, srgb: bool = False) -> Texture:
    """A [0, 1] map as an 8-bit texture (RGBA; one channel spread to all)."""
    data = np.asarray(array, np.float64)
    if data.ndim == 2:
        data = np.repeat(data[..., None], 4, axis=-1)
    return Texture((np.clip(data, 0, 1) * 255 + 0.5).astype(np.uint8), colorspace="srgb" if srgb else "linear")


class TimeMachineDemo(TimelineDemo):
    """The aging truck."""

    name = "timemachine"
    duration = DURATION

    def __init__(self, device):
        self.scene = Scene(name="timemachine")
        self.materials = self._materials()
        body = self.scene.add(Node("truck"))
        for part in truck.parts():
            material = self.materials[part.material]
            primitive = primitive_of(part.mesh, material)
            if part.material == "paint":  # its maps tile by the metre (PAINT_TILE, GRAIN_TILE)
                primitive.set_attribute("TEXCOORD_0", part.texcoords_in_metres())
            if part.material in ATLASED:  # where the part lies on the rust atlas
                primitive.set_attribute("TEXCOORD_1", part.atlas_coordinates())
            body.add(Node(part.name, matrix=part.matrix.astype(np.float32), mesh=Mesh([primitive])))
        self._add_garage()
        self.scene.add(looking_at("spot", (3.5, 7.0, 4.5), (0.0, 0.8, -0.3), light=Light(
            "spot", intensity=260.0, color=(1.0, 0.95, 0.85), outer_cone_angle=math.radians(34),
            inner_cone_angle=math.radians(22), cast_shadows=True, mask=TextureRef(self._spot_mask(), CLAMP))))
        self.scene.add(looking_at("fill", (-5.0, 4.0, -3.0), (0.0, 0.8, 0.0),
                                  light=Light("directional", intensity=0.35, color=(0.6, 0.7, 0.9))))
        self.camera = self.scene.add(Node("camera", camera=Camera(fov_y=math.radians(35.0), near=0.1, far=80.0)))
        self.view = View(self.scene, self.camera, background=(0.03, 0.035, 0.045),
                         ambient=AmbientOptions((0.08, 0.09, 0.11), (0.04, 0.035, 0.03)))
        self.play(self.record(self._pose))

    def _add_garage(self) -> None:
        """The set: a concrete floor of 3 m slabs and, behind the truck where the orbit looks, the
        corner of a barn of vertical planks, long enough to fill the view from every point of the orbit;
        they only receive shadows (the spotlight's map fits the truck)."""
        floor = Material("pbr", {"base_color": (0.8, 0.8, 0.8, 1.0), "metallic": 0.0, "roughness": 0.85},
                         {"base_color_map": TextureRef(Texture(textures.concrete(512), name="garage-floor"),
                                                       scale=(GARAGE_SIZE / 6.0,) * 2)},  # 3 m slabs
                         name="garage-floor", cast_shadows=False)
        self.scene.add(Node("floor", mesh=Mesh([primitive_of(primitives.plane((GARAGE_SIZE, GARAGE_SIZE)), floor)])))
        planks = Texture(np.ascontiguousarray(np.rot90(textures.wood_planks(512, 8, seed=5))), name="barn-planks")
        height = 5.0
        wall = Material("pbr", {"base_color": (0.55, 0.5, 0.45, 1.0), "metallic": 0.0, "roughness": 0.9},
                        {"base_color_map": TextureRef(planks, scale=(GARAGE_SIZE / 2.4, height / 2.4))},  # 30 cm planks
                        name="barn-wall", cast_shadows=False)
        panel = primitives.plane((GARAGE_SIZE, height))
        upright = transforms.rotation((1.0, 0.0, 0.0), math.pi / 2)  # the plane's +Y normal to +Z
        back = -GARAGE_WALL
        for name, turn, offset in (("back wall", 0.0, (0.0, height / 2, back)),
                                   ("side wall", math.pi / 2, (back, height / 2, 0.0))):
            placed = transforms.translation(offset) @ transforms.rotation((0.0, 1.0, 0.0), turn) @ upright
            self.scene.add(Node(name, matrix=placed, mesh=Mesh([primitive_of(panel, wall)])))

    @staticmethod
    def _spot_mask() -> Texture:
        """The spotlight's gobo: a soft disc broken by leaves' shadows."""
        size = 128
        v, u = np.mgrid[0:size, 0:size] / (size - 1) * 2 - 1
        disc = np.clip(1.2 - np.hypot(u, v) * 1.1, 0, 1)
        leaves = 0.55 + 0.45 * np.clip(value_noise((size, size), (6, 6), 61) * 1.6 - 0.3, 0, 1)
        return _map(np.repeat((disc * leaves)[..., None], 3, axis=-1), srgb=True)

    @staticmethod
    def _materials() -> dict[str, Material]:
        paint, wood, chrome, glass = truck.paint_maps(), truck.wood_maps(), truck.chrome_maps(), truck.glass_maps()
        brdf, rust = paint["brdf"], paint["rust_table"]
        # One highlight table for every aging material; the lenses reflect the studio the new chrome does,
        # the flat windows the barn round the truck, whose open door a flat pane shows as a bright band.
        highlight = TextureRef(Texture(specular_table().stored, colorspace="linear"), TABLE)
        surroundings = TextureRef(Texture(chrome["new"], kind="cube", colorspace="linear"))
        materials = {
            "paint": Material("aging_paint", {
                "paint_color": (1.0, 1.0, 1.0), "lacquer_albedo": brdf.model.diffuse, **brdf.params(),
                "bleach_color": (0.5, 0.56, 0.64),  # blue paint chalks to a pale grey-blue
                "bleach_rate": 0.012, "bubble_scale": 0.00004,
                **rust_table_params(rust)},
                {"paint_brdf_map": TextureRef(Texture(brdf.table.stored, colorspace="linear"), CLAMP),
                 "oxidation_map": TextureRef(_map(paint["oxidation"]), scale=PAINT_TILE),
                 "bubble_map": TextureRef(_map(paint["bubbles"]), scale=PAINT_TILE),
                 "bubble_surround": TextureRef(_map(paint["bubble_surround"]), scale=PAINT_TILE),
                 "rust_map": TextureRef(_map(paint["rust"]), texcoord=1),  # the rust atlas
                 "rust_grain_map": TextureRef(_map(paint["rust_grain"]), scale=GRAIN_TILE),
                 "rust_table": TextureRef(Texture(np.repeat(rust.stored, 3, -1), colorspace="linear"), TABLE),
                 "specular_table": highlight},
                name="truck-paint"),
            "wood": Material("aging_wood", {"color": (1.0, 1.0, 1.0), "crack_bump": 0.004},
                             {"grain_map": TextureRef(Texture(wood["grain"])),
                              "fade_map": TextureRef(_map(wood["fade"])),
                              "crack_map": TextureRef(_map(wood["cracks"])), "specular_table": highlight},
                             name="truck-wood"),
            "chrome": Material("aging_chrome", {"dust_rate": 0.015},
                               {"new_environment": TextureRef(Texture(chrome["new"], kind="cube", colorspace="linear")),
                                "old_environment": TextureRef(Texture(chrome["old"], kind="cube", colorspace="linear")),
                                "dust_map": TextureRef(_map(chrome["dust"])),
                                "rust_map": TextureRef(_map(chrome["rust"]), texcoord=1), "specular_table": highlight},
                               name="truck-chrome"),
            "glass": Material("aging_glass", {"fog_rate": 0.018},
                              {"interior": TextureRef(Texture(glass["interior"], kind="cube", colorspace="linear")),
                               "surroundings": surroundings,
                               "fog_map": TextureRef(_map(glass["fog"])), "specular_table": highlight},
                              name="truck-glass"),
            "window": Material("aging_glass", {"fog_rate": 0.012, "fog_blur": 3.0, "glass_shininess": 1200.0,
                                               "fog_color": (0.22, 0.21, 0.18)},  # grime over the dark cab
                               {"interior": TextureRef(Texture(glass["cab"], kind="cube", colorspace="linear")),
                                "surroundings": TextureRef(Texture(glass["barn"], kind="cube", colorspace="linear")),
                                "fog_map": TextureRef(_map(glass["fog"])), "specular_table": highlight},
                               name="truck-window"),
            "rubber": Material("pbr", {"base_color": (0.03, 0.03, 0.03, 1.0), "metallic": 0.0, "roughness": 0.8},
                               name="truck-rubber"),
        }
        return materials

    def camera_at(self, time: float) -> np.ndarray:
        """A slow orbit, a quarter turn over the timeline."""
        angle = math.radians(35.0) + 0.5 * math.pi * time / DURATION
        eye = np.array([8.5 * math.sin(angle), 2.8, 8.5 * math.cos(angle)])
        return np.linalg.inv(transforms.look_at(eye, (0.0, 1.0, -0.4)))

    def _pose(self, time: float) -> None:
        """Every aging material's age and the camera at ``time`` (recorded into the timeline)."""
        age = age_at(time)
        for name in AGING:
            self.materials[name].params["age"] = age
        self.camera.matrix = self.camera_at(time)
