"""A scene's animation as USD time samples. USD interpolates samples
linearly (quaternions by slerp) on one timeline, so each sampler is written
at the times that make that interpolation its own: a LINEAR sampler at its
keys; a STEP sampler at its keys and again an instant before each key with
the value it holds until then; a CUBICSPLINE sampler at its keys and every
1/24 s between them (the curve sampled, which is the one approximation).

:class:`Motion` evaluates one animation's channels at any time without
posing the scene, and remembers which channels were asked for, so that the
writer can say which it did not write."""

from __future__ import annotations

import numpy as np

from ..geometry.transforms import compose_trs, decompose
from ..scene import Animation, Node
from ..scene.node import TRANSFORM_PATHS

#: The stage's time codes per second (USD's default and the film rate DCC tools start at).
TIME_CODES_PER_SECOND = 24.0
#: How long before a STEP key the value it replaces is written again, at most (seconds).
STEP_LEAD = 1e-4
#: The layer's custom data that names the scene's animation.
ANIMATION_NAME = "demoengine:animation"


def sample_times(samplers, *, dense: bool = False) -> np.ndarray:
    """The seconds at which to sample ``samplers`` so that USD's linear interpolation between the samples
    reproduces them (see the module's docstring), sorted and unique; ``dense`` samples every 1/24 s
    between keys whatever the interpolation (for a value written through a curved function of it)."""
    times = []
    for sampler in samplers:
        keys = sampler.times
        times.append(keys)
        if len(keys) < 2:
            continue
        if sampler.interpolation == "STEP":
            times.append(keys[1:] - min(STEP_LEAD, float(np.diff(keys).min()) / 2))
        if sampler.interpolation == "CUBICSPLINE" or dense:
            times.append(np.arange(keys[0], keys[-1], 1.0 / TIME_CODES_PER_SECOND))
    return np.unique(np.concatenate(times)) if times else np.zeros(0)


def time_code(seconds: float) -> float:
    """The stage's time code of ``seconds`` (the writer starts the stage at time code 0)."""
    return float(seconds) * TIME_CODES_PER_SECOND


def own_trs(node: Node) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``node``'s own translation, rotation and scale (its matrix taken apart, for a node given one)."""
    if node.matrix is not None:
        return decompose(node.matrix)
    return (np.asarray(node.translation, np.float64), np.asarray(node.rotation, np.float64),
            np.asarray(node.scale, np.float64))


class Motion:
    """One animation's channels by what they drive (none for a scene without animation)."""

    def __init__(self, animation: Animation | None):
        channels = animation.channels if animation is not None else []
        self._by = {(id(c.target), c.path): c for c in channels}
        self._written: set[int] = set()

    def channel(self, target, path: str):
        """The channel driving ``path`` on ``target``, or None; asking marks it written."""
        found = self._by.get((id(target), path))
        if found is not None:
            self._written.add(id(found))
        return found

    def transform_channels(self, node: Node) -> list:
        """The channels driving ``node``'s translation, rotation and scale (those it has)."""
        return [c for c in (self.channel(node, path) for path in TRANSFORM_PATHS) if c is not None]

    def trs_at(self, node: Node, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``node``'s translation, rotation and scale at ``t``: its channels' values where it has them,
        else its own."""
        return tuple(np.asarray(c.sampler.evaluate(t, rotation=path == "rotation"))
                     if (c := self._by.get((id(node), path))) is not None else value
                     for path, value in zip(TRANSFORM_PATHS, own_trs(node)))

    def local_at(self, node: Node, t: float) -> np.ndarray:
        """``node``'s local matrix at ``t``."""
        if not any((id(node), path) in self._by for path in TRANSFORM_PATHS):
            return node.local_matrix()
        return compose_trs(*self.trs_at(node, t))

    def unwritten(self) -> list:
        """The channels nothing asked for."""
        return [c for c in self._by.values() if id(c) not in self._written]



#: Animated properties that are USD attributes: the engine's channel path, the attribute, and the factor
#: from the engine's value (metres for lengths) to USD's (a camera's focal length is in tenths of a unit).
CAMERA_ATTRIBUTES = {"focal_length": ("focalLength", 10.0), "f_number": ("fStop", 1.0),
                     "focus_distance": ("focusDistance", 1.0)}
LIGHT_ATTRIBUTES = {"intensity": ("inputs:intensity", 1.0), "color": ("inputs:color", 1.0)}
#: The PBR surface's parameters as UsdPreviewSurface inputs (base_color's alpha is the opacity input).
PREVIEW_INPUTS = {"params/base_color": ("inputs:diffuseColor", 1.0), "params/metallic": ("inputs:metallic", 1.0),
                  "params/roughness": ("inputs:roughness", 1.0), "params/emissive": ("inputs:emissiveColor", 1.0),
                  "params/ior": ("inputs:ior", 1.0), "params/clearcoat": ("inputs:clearcoat", 1.0),
                  "params/clearcoat_roughness": ("inputs:clearcoatRoughness", 1.0)}
#: The pbr surface's single numbers UsdPreviewSurface has inputs for: each input and USD's default.
PREVIEW_FLOATS = {"metallic": ("metallic", 0.0), "roughness": ("roughness", 0.5), "ior": ("ior", 1.5),
                  "clearcoat": ("clearcoat", 0.0), "clearcoat_roughness": ("clearcoatRoughness", 0.01)}
#: Where a surface's own parameters go (on the Material prim): ``demoengine:<name>``.
PARAMETER_PREFIX = "demoengine:"
#: Where a material's draw state beyond shading goes (alpha mode and cutoff, shadow casting), which no
#: USD schema holds: ``demoengine:state:<name>``.
STATE_PREFIX = PARAMETER_PREFIX + "state:"
#: A camera whose aspect follows the view it draws (the engine's None), which USD's apertures cannot say.
VIEW_ASPECT_ATTRIBUTE = PARAMETER_PREFIX + "aspect_follows_view"
#: A light's range, shadow map settings (``shadow:<field>``) and projected mask, which UsdLux lacks.
LIGHT_PREFIX = PARAMETER_PREFIX + "light:"
#: How a primitive's _OCCLUSION was baked (DEMOENGINE_baked_occlusion's fields), on its gprim.
BAKED_OCCLUSION_PREFIX = PARAMETER_PREFIX + "baked_occlusion:"
#: A node kept out of shadow maps (Node.cast_shadows false), on its Xform.
NODE_SHADOWS_ATTRIBUTE = PARAMETER_PREFIX + "cast_shadows"
#: A node declared not to move (Node.static: merged from the first frame), on its Xform.
NODE_STATIC_ATTRIBUTE = PARAMETER_PREFIX + "static"
