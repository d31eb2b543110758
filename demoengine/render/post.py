"""The post-processing chain: passes over ping-pong render targets after the
scene pass, sharing one full-screen triangle.

A pass runs in the ``"hdr"`` stage (linear, pre-exposed colour, before the
sRGB encoding; depth of field) or the ``"display"`` stage (display values
in [0, 1], after it; colour grading). The chain encodes between the stages
and the last pass writes the view's viewport of the target. A pass that
needs the scene drawn again (depth layers, lens samples) asks its context:
:meth:`PostContext.draw_scene` redraws the prepared frame, reusing its
shadow maps.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import ConfigError
from ..gpu import FULLSCREEN_STATE, Device, FullscreenPass, RenderTarget, Texture2D
from .frame import Frame, ScenePass
from .targets import TargetPool, TargetSpec

STAGES = ("hdr", "display")


@dataclass
class PostContext:
    """What a pass may use besides its source: the prepared frame (its view,
    size, lights, shadows, what is in view), the frame's HDR target with its
    depth texture, the chain (for scratch targets), and two things of the
    renderer's, not the renderer: ``redraw(target, ScenePass)`` draws the
    frame's scene again (its shadows reused) and ``scene_target(key, size)``
    is a target to draw it into (HDR colour and depth at the frame's samples
    per pixel), kept in the renderer's target pool under the pass's ``key``."""

    frame: Frame
    hdr: RenderTarget
    chain: "PostChain"
    redraw: Callable[[RenderTarget, ScenePass], None]
    scene_target: Callable[..., RenderTarget]

    @property
    def view(self):
        """The view being drawn."""
        return self.frame.view

    @property
    def size(self) -> tuple[int, int]:
        """The frame's size in pixels."""
        return self.frame.size

    @property
    def aspect(self) -> float:
        """Width over height of the frame."""
        return self.frame.aspect

    @property
    def near(self) -> float:
        """The camera's near plane (metres)."""
        return self.frame.view.camera.camera.near

    @property
    def far(self) -> float:
        """The camera's far plane (metres; inf when unbounded)."""
        far = self.frame.view.camera.camera.far
        return far if far is not None else np.inf

    def draw_scene(self, target: RenderTarget, *, view_matrix: np.ndarray | None = None,
                   projection: np.ndarray | None = None,
                   clear: tuple[float, float, float, float] | None = None) -> None:
        """Draw the frame's scene again into ``target`` (from :attr:`scene_target`), resolved, with
        another view matrix, projection or clear colour (see :class:`ScenePass`)."""
        self.redraw(target, ScenePass(view_matrix, projection, clear))


class PostPass(ABC):
    """A post-processing pass: ``apply`` draws ``destination`` from ``source``;
    ``stage`` says which side of the sRGB encoding it runs on; ``effect``
    is its name in timeline paths (``view/post/<effect>/<option>``) and
    scene files."""

    stage = "hdr"
    effect = ""

    @abstractmethod
    def apply(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        """Draw this pass's result of ``source`` into ``destination``."""

    def release(self) -> None:
        """Free the pass's GPU objects (none unless a pass makes some)."""


class PostChain:
    """Runs a view's passes; keeps its ping-pong and scratch targets in ``targets`` (the renderer's pool;
    without one, a pool of its own), and owns the encode passes."""

    def __init__(self, device: Device, targets: TargetPool | None = None):
        self.device = device
        self._own_targets = targets is None
        self.targets = TargetPool(device) if targets is None else targets
        self._encode = FullscreenPass(device, "post/encode_srgb.frag.glsl")
        # Into an sRGB target the encode pass writes linear colour and the target encodes it.
        self._encode_by_target = FullscreenPass(device, "post/encode_srgb.frag.glsl", defines={"TARGET_ENCODES": True},
                                                state=FULLSCREEN_STATE.replace(srgb_write=True))
        # Into a float target: linear values as they are, or display values decoded back to linear.
        self._linear = FullscreenPass(device, "post/encode_srgb.frag.glsl", defines={"LINEAR_OUTPUT": True})
        self._decode = FullscreenPass(device, "post/encode_srgb.frag.glsl", defines={"DECODE": True})

    def target(self, size: tuple[int, int], key, format: str = "rgba16f") -> RenderTarget:
        """A colour-only target of ``size`` kept for reuse under ``key``."""
        return self.targets.get(("post", key, format), size, TargetSpec((format,), depth=None), label=f"post-{key}")

    def run(self, context: PostContext, target: RenderTarget, viewport) -> None:
        """Apply the view's post passes to the HDR frame and write the result into ``target``."""
        passes = list(context.view.post)
        for p in passes:
            if p.stage not in STAGES:
                raise ConfigError(f"post pass {type(p).__name__} has stage {p.stage!r}, not one of {STAGES}")
        size = context.size
        source = context.hdr.color_textures[0]
        for index, p in enumerate(q for q in passes if q.stage == "hdr"):
            destination = self.target(size, ("hdr", index % 2))
            p.apply(context, source, destination)
            source = destination.color_textures[0]
        display = [q for q in passes if q.stage == "display"]
        if not display:
            self._draw_final(self._linear if target.is_float else None, source, target, viewport)
            return
        encoded = self.target(size, ("display", 0))
        self._draw_final(None, source, encoded, None)
        source = encoded.color_textures[0]
        for index, p in enumerate(display):
            last = index == len(display) - 1 and not target.is_float
            destination = target if last else self.target(size, ("display", (index + 1) % 2))
            if last:
                target.set_viewport(viewport)
            p.apply(context, source, destination)
            source = destination.color_textures[0]
        target.set_viewport(None)
        if target.is_float:  # display passes work on display values: decoded, they are linear again
            self._draw_final(self._decode, source, target, viewport)

    def _draw_final(self, program: FullscreenPass | None, source: Texture2D, destination: RenderTarget,
                    viewport) -> None:
        """``program`` (by default the sRGB encoding: the target's own for an sRGB target) from
        ``source`` into ``destination``."""
        if program is None:
            program = self._encode_by_target if destination.is_srgb else self._encode
        destination.set_viewport(viewport)
        program.draw(destination, textures={"u_color": source})
        destination.set_viewport(None)

    def release(self) -> None:
        """Free the encode passes' vertex arrays, and the targets when the pool is the chain's own."""
        if self._own_targets:
            self.targets.release()
        for program in (self._encode, self._encode_by_target, self._linear, self._decode):
            program.release()
