"""The Dawn demo: a fairy's head and shoulders, her face blending
expressions over 25 blendshapes on a skinned neck, shoulders and arms, with
combed strand hair, lit only by an environment through the skin shader.
``skin`` picks the 2003 shader as the GeForce FX talk wrote it or the
pre-integrated scattering beside it; depth of field holds the focus on her
eyes and a colour matrix warms the grade. ``view_at(t)`` is a pure
function of time.
"""

from __future__ import annotations

import math

import numpy as np

from ..effects import ColorMatrix, ColorMatrixOptions, DepthOfField, DepthOfFieldOptions
from ..geometry import primitives, textures, transforms
from ..params import Param
from ..render import View
from ..render.deformation import MORPH_WEIGHT_EPSILON
from ..scene import Camera, Environment, Material, Mesh, Node, Primitive, Scene, Skin, Texture
from . import dawn_character as character
from . import dawn_setting as setting
from . import dawn_wings
from .base import TimelineDemo
from .content import inverse_binds, primitive_of, skeleton, sky_dome, smoothstep

DURATION = 12.0
#: The expression timeline: (blendshape, peak weight, start, full, hold until, gone) in seconds.
EXPRESSIONS = (("smile", 0.9, 0.6, 1.4, 2.8, 3.6), ("surprise", 0.85, 3.4, 3.9, 4.6, 5.3),
               ("anger", 0.8, 5.2, 5.9, 6.9, 7.6), ("sadness", 0.75, 7.4, 8.1, 8.8, 9.5),
               ("smirk_L", 0.9, 9.3, 9.8, 11.0, 11.8), ("brow_up_R", 0.7, 9.6, 10.1, 11.0, 11.7))
#: Blinks: the times each starts; one takes BLINK seconds.
BLINKS = (0.3, 2.9, 5.0, 6.4, 8.9, 10.6)
BLINK = 0.16
SKINS = {"2003": "skin_2003", "modern": "skin_preintegrated"}
#: Her wings' beats a second (a fairy's slow flutter, not an insect's blur: a frame at 30 fps sees it move).
WING_BEATS = 1.6


def envelope(time: float, start: float, full: float, hold: float, gone: float) -> float:
    """0 before ``start``, rising smoothly to 1 at ``full``, held to ``hold``, gone by ``gone``."""
    return float(smoothstep(start, full, time) * (1.0 - smoothstep(hold, gone, time)))


def expression_weights(time: float, names: list[str]) -> np.ndarray:
    """Every blendshape's weight at ``time``: the timeline's expressions,
    blinks, and a little talking on the jaw while she is surprised or angry."""
    weights = dict.fromkeys(names, 0.0)
    for name, peak, *times in EXPRESSIONS:
        weights[name] += peak * envelope(time, *times)
    blink = max((math.sin(math.pi * min(max((time - start) / BLINK, 0.0), 1.0)) for start in BLINKS), default=0.0)
    weights["blink_L"] = weights["blink_R"] = blink
    talking = envelope(time, 5.5, 5.8, 6.8, 7.1)
    weights["jaw_open"] += 0.25 * talking * (0.5 + 0.5 * math.sin(17.0 * time))
    weights["squint_L"] += 0.2 * envelope(time, 0.6, 1.4, 2.8, 3.6)
    return np.array([weights[n] for n in names], dtype=np.float32)


class DawnDemo(TimelineDemo):
    """Dawn on a procedural body; ``skin`` is ``"2003"`` (the talk's shader)
    or ``"modern"`` (pre-integrated scattering)."""

    name = "dawn"
    duration = DURATION
    options = (Param("skin", "enum", "2003", choices=tuple(SKINS), animatable=False,
                     doc="the 2003 cube-map skin shader, or pre-integrated subsurface scattering"),)

    def __init__(self, device, *, skin: str = "2003"):
        self.scene = Scene(name="dawn")
        head, _, marks = character.build_head()
        body = character.build_body()
        strands, self.hair_roots = character.build_hair(head)
        self.joints = skeleton(self.scene, character.JOINTS)
        rig = Skin(self.joints, inverse_binds(character.JOINTS))
        skin_material, body_material = self._skin_materials(SKINS[skin])
        self.target_names = head.target_names
        face_hair = character.build_face_hair(head, marks)
        brow_material = Material("hair", {"root_color": (0.035, 0.02, 0.012), "tip_color": (0.08, 0.045, 0.025),
                                          "shading": "marschner", "specular_color": (0.05, 0.045, 0.04),
                                          "opacity": 1.0, "shadow_density": 0.3},
                                 alpha_mode="blend", double_sided=True, name="brows-and-lashes")
        self.face = self.scene.add(Node("face", mesh=Mesh([
            Primitive(head.attributes, head.indices, material=skin_material, targets=head.targets, name="head"),
            Primitive(face_hair.attributes, face_hair.indices, material=brow_material, targets=face_hair.targets,
                      name="brows-and-lashes")]), skin=rig))
        dress = character.build_dress()
        fabric = Material("pbr", {"base_color": (0.16, 0.3, 0.12, 1.0), "metallic": 0.0, "roughness": 0.75},
                          name="dawn-dress")
        self.scene.add(Node("body", mesh=Mesh([Primitive(body.attributes, body.indices, material=body_material,
                                                         name="body"),
                                               Primitive(dress.attributes, dress.indices, material=fabric,
                                                         name="dress")]), skin=rig))
        hair_material = Material("hair", {"root_color": (0.11, 0.05, 0.025), "tip_color": (0.3, 0.15, 0.06),
                                          "shading": "marschner", "specular_color": (0.22, 0.2, 0.18),
                                          "opacity": 0.75, "shadow_density": 0.5},
                                 alpha_mode="blend", double_sided=True, cast_shadows=True, name="hair")
        self.scene.add(Node("hair", mesh=Mesh([Primitive(strands.attributes, strands.indices,
                                                         material=hair_material, name="strands")]), skin=rig))
        wings = dawn_wings.build_wings()
        membrane = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.25,
                                    "iridescence": 1.0, "iridescence_ior": 1.35,
                                    "iridescence_thickness_minimum": 250.0, "iridescence_thickness_maximum": 650.0},
                            {"base_color_map": Texture(dawn_wings.wing_texture(), name="dawn-wing")},
                            alpha_mode="blend", double_sided=True, cast_shadows=False, name="dawn-wings")
        self.scene.add(Node("wings", mesh=Mesh([Primitive(wings.attributes, wings.indices, material=membrane,
                                                          name="wings")]), skin=rig))
        self.eyes = self._build_eyes(character.eye_centres(marks))
        self._add_tree()
        # A soft dusk behind her, out of focus some four metres off (inside the lens's 5 m far plane from every
        # point of the camera's path): a warm glow low, a deep blue above, dark foliage below, and the
        # last light through the leaves about her horizon as soft discs, so the frame is a place.
        leaves = Texture(textures.bokeh(seed=7), name="dusk-leaves")
        self.scene.add(sky_dome(3.5, zenith=(0.012, 0.018, 0.04), horizon=(0.07, 0.045, 0.03),
                                below=(0.012, 0.018, 0.012), softness=0.6, name="dusk", texture=leaves,
                                gain=1.0 / 0.16))
        self.lens = Camera(fov_y=math.radians(24.0), near=0.05, far=5.0, f_number=2.0, focus_distance=0.6)
        self.camera = self.scene.add(Node("camera", camera=self.lens))
        self.dof = DepthOfField(device, DepthOfFieldOptions(technique="gather", max_coc=0.02))
        self.grade = ColorMatrix(device, ColorMatrixOptions(saturation=1.08, brightness=1.02, contrast=1.06,
                                                            hue=0.03))
        self.post = [self.dof, self.grade]
        environment = Environment.procedural("studio")
        environment.rotation = 35.0
        self.view = View(self.scene, self.camera, environment=environment, background=(0.02, 0.025, 0.035),
                         post=self.post)
        self.play(self.record(self._pose))

    # -- building ------------------------------------------------------------------------------
    @staticmethod
    def _skin_materials(surface: str) -> tuple[Material, Material]:
        maps = character.head_maps()
        if surface == "skin_2003":
            params = {"color": (1.0, 1.0, 1.0), "blood_color": (1.0, 1.0, 1.0), "pass_through": 0.12,
                      "blood_power": 3.0, "front_specular": 0.05, "side_specular": 0.14, "specular_roughness": 0.5}
            textures = {"color_map": Texture(maps["color_map"], name="dawn-color"),
                        "bump_map": Texture(maps["bump_map"], colorspace="linear", name="dawn-bump"),
                        "blood_color_map": Texture(maps["blood_color_map"], name="dawn-blood"),
                        "blood_transmission_map": Texture(maps["blood_transmission_map"], colorspace="linear",
                                                          name="dawn-transmission")}
            body = dict(params, color=(0.6, 0.4, 0.31), blood_color=(0.65, 0.09, 0.06), front_specular=0.02,
                        side_specular=0.06, pass_through=0.05, specular_roughness=0.55)
        else:
            params = {"color": (1.0, 1.0, 1.0), "roughness": 0.42}
            textures = {"color_map": Texture(maps["color_map"], name="dawn-color")}
            body = {"color": (0.6, 0.4, 0.31), "roughness": 0.55}
        return Material(surface, params, textures, name="dawn-skin"), Material(surface, body, name="dawn-body")

    def _add_tree(self) -> None:
        """The bough behind her, its twigs in leaf (demos/dawn_setting.py): dark bark, leaves masked by
        their texture's alpha and lit from both faces; the tree stands still."""
        bark = Material("pbr", {"base_color": (0.035, 0.026, 0.018, 1.0), "metallic": 0.0, "roughness": 0.9},
                        name="dawn-bark")
        leaf = Material("pbr", {"base_color": (0.55, 0.55, 0.5, 1.0), "metallic": 0.0, "roughness": 0.6},
                        {"base_color_map": Texture(textures.leaf(128), name="dawn-leaf")}, alpha_mode="mask",
                        double_sided=True, name="dawn-leaves")
        self.scene.add(Node("tree", mesh=Mesh([primitive_of(setting.build_bark(), bark),
                                               primitive_of(setting.build_leaves(), leaf)])))

    def _build_eyes(self, centres) -> list[Node]:
        head = self.joints[character.JOINT["head"]]
        head_position = np.asarray(character.JOINTS[character.JOINT["head"]][2])
        sphere = primitives.uv_sphere(character.EYE_RADIUS, 40, 20)
        material = Material("eye", {"iris_color": (0.1, 0.3, 0.42)}, name="dawn-eyes")
        eyes = []
        for side, centre in zip("LR", centres):
            primitive = Primitive({"POSITION": sphere.positions, "NORMAL": sphere.normals,
                                   "TEXCOORD_0": sphere.texcoords}, sphere.indices, material=material)
            eyes.append(head.add(Node(f"eye_{side}", translation=tuple(centre - head_position),
                                      mesh=Mesh([primitive]))))
        return eyes

    # -- the timeline --------------------------------------------------------------------------
    def _pose(self, time: float) -> None:
        """Her face, head, arms and eyes, the camera and its focus at ``time`` (recorded into the timeline)."""
        time = float(time)
        self.face.weights = expression_weights(time, self.target_names)
        joint = {node.name: node for node in self.joints}
        yaw = 0.32 * math.sin(0.45 * time) + 0.12 * math.sin(1.3 * time + 0.4)
        pitch = -0.06 + 0.09 * math.sin(0.7 * time + 1.0) - 0.08 * envelope(time, 7.4, 8.1, 8.8, 9.5)
        tilt = 0.07 * math.sin(0.5 * time + 2.0)
        joint["neck"].rotation = _euler(0.4 * pitch, 0.35 * yaw, 0.3 * tilt)
        joint["head"].rotation = _euler(0.6 * pitch, 0.65 * yaw, 0.7 * tilt)
        for side, s in (("L", 1.0), ("R", -1.0)):
            phase = 0.0 if s > 0 else 1.7
            raise_arm = 0.25 + 0.2 * math.sin(0.6 * time + phase)
            joint[f"shoulder_{side}"].rotation = _euler(-0.35 - 0.15 * math.sin(0.4 * time + phase), 0.0,
                                                        s * raise_arm)
            joint[f"elbow_{side}"].rotation = _euler(-(0.5 + 0.35 * math.sin(0.8 * time + phase)), 0.0, 0.0)
        for side, s in (("L", 1.0), ("R", -1.0)):  # a fairy's flutter: quick beats folding back, a slow drift
            beat = 0.22 * math.sin(2 * math.pi * WING_BEATS * time) + 0.08 * math.sin(0.7 * time)
            joint[f"wing_{side}"].rotation = _euler(0.05 * math.sin(2 * math.pi * WING_BEATS * time + 0.6),
                                                    s * (0.12 + beat), 0.0)
        gaze = _euler(0.05 * math.sin(1.9 * time), 0.18 * math.sin(0.9 * time + 0.3) - 0.15 * yaw, 0.0)  # eyes lead
        forward = transforms.quaternion_from_axis_angle((1.0, 0.0, 0.0), math.pi / 2)  # the sphere's +Y to +Z
        for eye in self.eyes:
            eye.rotation = transforms.quaternion_multiply(gaze, forward)
        angle = 0.25 * math.sin(0.2 * time) - 0.15
        distance = 0.9 - 0.22 * smoothstep(0.0, DURATION, time)  # a slow push in
        eye_point = np.array([math.sin(angle) * distance, 0.0 + 0.02 * math.sin(0.3 * time),
                              math.cos(angle) * distance])
        target = np.array([0.0, -0.075 + 0.04 * smoothstep(0.0, DURATION, time), 0.0])
        self.camera.matrix = np.linalg.inv(transforms.look_at(eye_point, target))
        forward_axis = (target - eye_point) / np.linalg.norm(target - eye_point)
        self.lens.focus_distance = float(np.dot(np.array([0.0, 0.014, 0.075]) - eye_point, forward_axis))

    def active_blendshapes(self, time: float) -> int:
        """How many blendshapes have a weight at ``time`` (what the vertex stage sums)."""
        return int((np.abs(expression_weights(time, self.target_names)) > MORPH_WEIGHT_EPSILON).sum())


def _euler(x: float, y: float, z: float) -> np.ndarray:
    """A rotation about Y, then X, then Z (head turn, nod, tilt), as a quaternion."""
    q = transforms.quaternion_from_axis_angle((0.0, 1.0, 0.0), y)
    q = transforms.quaternion_multiply(q, transforms.quaternion_from_axis_angle((1.0, 0.0, 0.0), x))
    return transforms.quaternion_multiply(q, transforms.quaternion_from_axis_angle((0.0, 0.0, 1.0), z))
