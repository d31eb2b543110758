"""The kinds of pass, as data (Filament's pass/variant split): what each
draws, whether lights and shadows are compiled into its programs, which
fragment stage it runs, the define its GLSL tests, and the pipeline state
it imposes. The renderer's executor (render/passes.py) and the program
variants (render/variants.py, ``Variant.filtered``) read this table and
nothing else about a kind, so a new kind of pass is one row here and the
GLSL under its define.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

#: Slope-scaled and constant depth offset of shadow-map draws, against acne.
SHADOW_POLYGON_OFFSET = (2.0, 4.0)
CAPTURE_FRAGMENT = "render/capture.frag.glsl"
#: What a pass may draw, of the draws it is offered: ``solid`` those drawn neither order-independently
#: nor through the frame behind them, ``layered`` the order-independent ones, ``transmitting`` those
#: that see through to the frame behind them, ``casters`` the shadow casters, ``chosen`` all it is given.
SELECTIONS = ("solid", "layered", "transmitting", "casters", "chosen")
#: The feature define (``Param.feature``) of a surface whose light passes through it from what is drawn
#: behind (KHR_materials_transmission): such draws go in the transmission pass, after the others.
TRANSMISSION_FEATURE = "HAS_TRANSMISSION"


@dataclass(frozen=True)
class PassKind:
    """One kind of pass. ``fragment``: ``"surface"`` (the surface's shading), ``"cutout"`` (the
    surface's only where a material's alpha cuts it out, else no fragment stage at all) or a fixed
    fragment file. ``surface_state``: the pass starts from the surface's and material's pipeline state
    (culling, blending, depth) before ``state`` overrides it."""

    name: str
    selects: str
    shaded: bool
    fragment: str
    define: str | None
    surface_state: bool
    state: tuple = ()  # (PipelineState field, value) overrides
    mode: str | None = None  # a topology every vertex is drawn with, in order (None: the primitive's, indexed)
    doc: str = ""

    def __post_init__(self):
        if self.selects not in SELECTIONS:
            raise ConfigError(f"pass kind {self.name!r} selects {self.selects!r}, not one of {SELECTIONS}")

    @property
    def fixed_fragment(self) -> str | None:
        """The fragment file every program of this kind runs, or None where the surface decides."""
        return None if self.fragment in ("surface", "cutout") else self.fragment

    def keeps(self, draw_list, draws: np.ndarray) -> np.ndarray | None:
        """Which of the offered ``draws`` (rows of the draw list) this kind draws, as a mask over them
        (None: all of them)."""
        if self.selects == "solid":
            return ~(draw_list.order_independent[draws] | draw_list.transmitting[draws])
        if self.selects == "layered":
            return draw_list.order_independent[draws]
        if self.selects == "transmitting":
            return draw_list.transmitting[draws]
        if self.selects == "casters":
            return draw_list.casts[draws]
        return None


PASS_KINDS = {kind.name: kind for kind in (
    PassKind("color", "solid", shaded=True, fragment="surface", define=None, surface_state=True,
             doc="the camera's draws, opaque, masked and blended (blended ones back to front)"),
    PassKind("oit", "layered", shaded=True, fragment="surface", define="PASS_OIT", surface_state=True,
             state=(("blend", "weighted"),),
             doc="weighted blended transparency: draws marked order-independent, into accumulation targets"),
    PassKind("transmission", "transmitting", shaded=True, fragment="surface", define=None, surface_state=True,
             doc="draws whose light comes through them (glass): over the colour pass's opaque frame, which "
                 "they sample refracted (u_transmission_source)"),
    PassKind("depth", "casters", shaded=False, fragment="cutout", define="PASS_DEPTH", surface_state=False,
             state=(("cull", "none"), ("polygon_offset", SHADOW_POLYGON_OFFSET), ("color_mask", (False,) * 4)),
             doc="a shadow map: the casters in the light's frustum, depth only"),
    PassKind("capture", "chosen", shaded=False, fragment=CAPTURE_FRAGMENT, define="PASS_CAPTURE",
             surface_state=False, state=(("depth_test", False), ("depth_write", False), ("cull", "none")),
             mode="points", doc="every deformed vertex of one draw, written into float targets for readback"),
)}
