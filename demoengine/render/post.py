"""The post-processing chain: passes over ping-pong render targets after the
scene pass, sharing one full-screen triangle.

A pass runs in the ``"hdr"`` stage (linear HDR colour, before the sRGB
encoding; depth of field) or the ``"display"`` stage (display values in
[0, 1], after it; colour grading). The chain encodes between the stages and
the last pass writes the view's viewport of the target.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..gpu import Device, FullscreenPass, RenderTarget, Texture2D

STAGES = ("hdr", "display")


@dataclass
class PostContext:
    """What a pass may read besides its source: the frame's HDR target (with
    its depth texture), the renderer (to draw the scene again), the view, the
    camera's near and far planes (far inf when unbounded) and the chain (for
    scratch targets)."""

    renderer: object
    view: object
    hdr: RenderTarget
    size: tuple[int, int]
    near: float
    far: float
    chain: "PostChain"

    @property
    def aspect(self) -> float:
        """Width over height of the frame."""
        return self.size[0] / self.size[1]


class PostPass(ABC):
    """A post-processing pass: ``apply`` draws ``destination`` from ``source``;
    ``stage`` says which side of the sRGB encoding it runs on."""

    stage = "hdr"

    @abstractmethod
    def apply(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        """Draw this pass's result of ``source`` into ``destination``."""

    def release(self) -> None:
        """Free the pass's GPU objects (none unless a pass makes some)."""


class PostChain:
    """Runs a view's passes; owns the ping-pong targets and the encode pass."""

    def __init__(self, device: Device):
        self.device = device
        self._encode = FullscreenPass(device, "post/encode_srgb.frag.glsl")
        self._targets: dict[tuple, RenderTarget] = {}

    def target(self, size: tuple[int, int], key, format: str = "rgba16f") -> RenderTarget:
        """A colour-only target of ``size`` kept for reuse under ``key``."""
        existing = self._targets.get((key, format))
        if existing is None:
            existing = self._targets[(key, format)] = RenderTarget(self.device, size, color=(format,), depth=None,
                                                                   label=f"post-{key}")
        existing.resize(size)
        return existing

    def run(self, renderer, view, hdr: RenderTarget, target: RenderTarget, viewport) -> None:
        """Apply ``view.post`` to the HDR frame and write the result into ``target``."""
        passes = list(getattr(view, "post", ()))
        for p in passes:
            if p.stage not in STAGES:
                raise ConfigError(f"post pass {type(p).__name__} has stage {p.stage!r}, not one of {STAGES}")
        camera = view.camera.camera
        size = hdr.size
        context = PostContext(renderer, view, hdr, size, camera.near, camera.far if camera.far else np.inf, self)
        source = hdr.color_textures[0]
        for index, p in enumerate(q for q in passes if q.stage == "hdr"):
            destination = self.target(size, ("hdr", index % 2))
            p.apply(context, source, destination)
            source = destination.color_textures[0]
        display = [q for q in passes if q.stage == "display"]
        if not display:
            self._draw_encoded(source, target, viewport, view.exposure)
            return
        encoded = self.target(size, ("display", 0))
        self._draw_encoded(source, encoded, None, view.exposure)
        source = encoded.color_textures[0]
        for index, p in enumerate(display):
            last = index == len(display) - 1
            destination = target if last else self.target(size, ("display", (index + 1) % 2))
            if last:
                target.set_viewport(viewport)
            p.apply(context, source, destination)
            source = destination.color_textures[0]
        target.set_viewport(None)

    def _draw_encoded(self, source: Texture2D, destination: RenderTarget, viewport, exposure: float) -> None:
        destination.set_viewport(viewport)
        self._encode.draw(destination, textures={"u_color": source}, params={"u_exposure": float(exposure)})
        destination.set_viewport(None)

    def release(self) -> None:
        """Free the targets and the encode pass's vertex array."""
        for t in self._targets.values():
            t.release()
        self._targets.clear()
        self._encode.release()
