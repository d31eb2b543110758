"""Pipeline state as an immutable value, and the one cache per context that
applies only what differs from what it set last.

OpenGL state cannot be cheaply read back through moderngl, so the cache
remembers what it set. Code that touches GL behind its back (an imgui
renderer, a bare moderngl draw) must call :meth:`StateCache.reset` after.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, fields

import moderngl

from ..errors import ConfigError

_DEPTH_FUNCS = ("<", "<=", ">", ">=", "==", "!=", "0", "1")
_CULL = ("none", "back", "front")
_FRONT = ("ccw", "cw")

# Blend modes: (source RGB, destination RGB, source alpha, destination alpha) factors.
_BLEND_FACTORS: dict[str, tuple[int, int, int, int] | None] = {
    "opaque": None,
    "alpha": (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA, moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA),
    "premultiplied": (moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA, moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA),
    "additive": (moderngl.ONE, moderngl.ONE, moderngl.ONE, moderngl.ONE),
    "multiply": (moderngl.DST_COLOR, moderngl.ZERO, moderngl.DST_ALPHA, moderngl.ZERO),
    "weighted": (moderngl.ONE, moderngl.ONE, moderngl.ZERO, moderngl.ONE_MINUS_SRC_ALPHA),
}
#: Blend modes by name: ``opaque`` (no blending), ``alpha`` (over, straight
#: alpha), ``premultiplied`` (over, premultiplied alpha), ``additive``, ``multiply``,
#: ``weighted`` (weighted blended transparency's accumulation: colour summed,
#: alpha the product of 1 - alpha, the revealage).
BLEND_MODES = tuple(_BLEND_FACTORS)
_GL_FRAMEBUFFER_SRGB = 0x8DB9


@dataclass(frozen=True)
class PipelineState:
    """Fixed-function state for a draw.

    ``depth_func`` compares the incoming depth with the stored one; ``blend``
    is a key of :data:`BLEND_MODES`; ``cull`` removes ``"back"``, ``"front"`` or
    ``"none"`` of the faces; ``polygon_offset`` is (factor, units) as for
    ``glPolygonOffset`` (shadow passes use it against acne); ``color_mask``
    enables writing R, G, B, A; ``srgb_write`` encodes the linear colour a
    shader writes into an sRGB target (GL_FRAMEBUFFER_SRGB; other targets
    store what is written either way); ``point_size`` is the width in pixels
    points are rasterized at (glPointSize).
    """

    depth_test: bool = True
    depth_write: bool = True
    depth_func: str = "<"
    blend: str = "opaque"
    cull: str = "back"
    front_face: str = "ccw"
    polygon_offset: tuple[float, float] = (0.0, 0.0)
    color_mask: tuple[bool, bool, bool, bool] = (True, True, True, True)
    srgb_write: bool = False
    point_size: float = 1.0

    def __post_init__(self):
        for name, value, allowed in (("depth_func", self.depth_func, _DEPTH_FUNCS),
                                     ("blend", self.blend, BLEND_MODES),
                                     ("cull", self.cull, _CULL), ("front_face", self.front_face, _FRONT)):
            if value not in allowed:
                raise ConfigError(f"pipeline state {name} {value!r} is not one of {allowed}")
        if len(self.polygon_offset) != 2 or len(self.color_mask) != 4:
            raise ConfigError("polygon_offset is (factor, units) and color_mask has four booleans")
        object.__setattr__(self, "polygon_offset", tuple(float(v) for v in self.polygon_offset))
        object.__setattr__(self, "color_mask", tuple(bool(v) for v in self.color_mask))
        object.__setattr__(self, "srgb_write", bool(self.srgb_write))
        if not self.point_size > 0:
            raise ConfigError(f"pipeline state point_size {self.point_size} must be positive")
        object.__setattr__(self, "point_size", float(self.point_size))

    def replace(self, **changes) -> "PipelineState":
        """A copy with some fields changed."""
        return PipelineState(**{**self.__dict__, **changes})


#: The fields in the order the cache compares them.
STATE_FIELDS = tuple(f.name for f in fields(PipelineState))


class ModernglStateBackend:
    """Sets one pipeline-state field in GL through moderngl. Masks belong to
    the bound framebuffer in moderngl, so they are set on it."""

    def __init__(self, ctx: moderngl.Context):
        self._ctx = ctx
        self.target = None  # the moderngl framebuffer bound last
        # A window's framebuffer, or framebuffer 0 of a headless context: bound
        # before a framebuffer is deleted, since moderngl rebinds the one it
        # thinks is current whenever it makes another.
        self._default = ctx.screen if ctx.screen is not None else ctx.detect_framebuffer(0)

    def depth_test(self, on: bool) -> None:
        (self._ctx.enable if on else self._ctx.disable)(moderngl.DEPTH_TEST)

    def depth_write(self, on: bool) -> None:
        if self.target is not None:
            self.target.depth_mask = on
            self.target.use()  # moderngl applies a bound framebuffer's masks on use()

    def depth_func(self, func: str) -> None:
        self._ctx.depth_func = func

    def blend(self, mode: str) -> None:
        factors = _BLEND_FACTORS[mode]
        if factors is None:
            self._ctx.disable(moderngl.BLEND)
        else:
            self._ctx.enable(moderngl.BLEND)
            self._ctx.blend_func = factors
            self._ctx.blend_equation = moderngl.FUNC_ADD

    def cull(self, faces: str) -> None:
        if faces == "none":
            self._ctx.disable(moderngl.CULL_FACE)
        else:
            self._ctx.enable(moderngl.CULL_FACE)
            self._ctx.cull_face = faces

    def front_face(self, winding: str) -> None:
        self._ctx.front_face = winding

    def polygon_offset(self, offset: tuple[float, float]) -> None:
        self._ctx.polygon_offset = offset

    def srgb_write(self, on: bool) -> None:
        (self._ctx.enable_direct if on else self._ctx.disable_direct)(_GL_FRAMEBUFFER_SRGB)

    def patch_vertices(self, count: int) -> None:
        self._ctx.patch_vertices = count

    def point_size(self, size: float) -> None:
        self._ctx.point_size = size

    def color_mask(self, mask: tuple[bool, bool, bool, bool]) -> None:
        if self.target is not None:
            _set_color_mask(self.target, mask)
            self.target.use()  # moderngl applies a bound framebuffer's masks on use()

    def bind_target(self, framebuffer, state: PipelineState | None) -> None:
        """Bind a framebuffer, giving it the current masks first (moderngl
        applies a framebuffer's own masks when it is bound)."""
        if state is not None:
            framebuffer.depth_mask = state.depth_write
            _set_color_mask(framebuffer, state.color_mask)
        framebuffer.use()
        self.target = framebuffer


    def unbind(self, framebuffers) -> None:
        """Bind the default framebuffer if one of ``framebuffers`` is bound."""
        if self.target is not None and any(self.target is fb for fb in framebuffers):
            self._default.use()
            self.target = None


def _set_color_mask(framebuffer, mask: tuple[bool, bool, bool, bool]) -> None:
    attachments = len(framebuffer.color_attachments)
    if attachments == 1:
        framebuffer.color_mask = mask
    elif attachments > 1:
        framebuffer.color_mask = (mask,) * attachments


class StateCache:
    """The one owner of GL state for a context.

    ``apply(state)`` changes only the fields that differ from the last state
    applied and counts each change in ``changes``; texture units and the bound
    render target are tracked the same way. ``reset()`` forgets everything, so
    the next ``apply`` sets every field.
    """

    def __init__(self, device, backend=None):
        self._gl = backend if backend is not None else ModernglStateBackend(device.gl)
        self.current: PipelineState | None = None
        self.changes = 0
        self.texture_binds = 0
        self.target_binds = 0
        self._units: dict[int, tuple[object, object]] = {}
        self._target = None
        self._patch_vertices: int | None = None
        self._block_bindings: dict[str, int] = {}

    def apply(self, state: PipelineState) -> int:
        """Make ``state`` current; return how many fields had to change."""
        current = self.current
        if current is state:
            return 0
        gl = self._gl
        changed = 0
        for name in STATE_FIELDS:
            value = getattr(state, name)
            if current is None or getattr(current, name) != value:
                getattr(gl, name)(value)
                changed += 1
        self.current = state
        self.changes += changed
        return changed

    @contextmanager
    def srgb_write_off(self):
        """GL_FRAMEBUFFER_SRGB off for the block, whatever the current state says
        (clears store exactly the colour given; see RenderTarget.clear)."""
        on = self.current is None or self.current.srgb_write
        if on:
            self._gl.srgb_write(False)
        try:
            yield
        finally:
            if self.current is not None and self.current.srgb_write:
                self._gl.srgb_write(True)

    def set_patch_vertices(self, count: int) -> None:
        """Vertices per patch of the following patch draws (tessellation)."""
        if count != self._patch_vertices:
            self._gl.patch_vertices(int(count))
            self._patch_vertices = count
            self.changes += 1

    def use_target(self, target) -> None:
        """Bind a render target (anything with a moderngl ``_framebuffer``)."""
        if target is self._target:
            return
        self._gl.bind_target(target._framebuffer, self.current)
        self._target = target
        self.target_binds += 1

    @property
    def target(self):
        """The render target bound last."""
        return self._target

    def reset_target(self) -> None:
        """Forget which target is bound (after a blit rebinds framebuffers)."""
        self._target = None

    def release_target(self, target, framebuffers) -> None:
        """Unbind a render target's framebuffers before they are deleted."""
        self._gl.unbind(framebuffers)
        if self._target is target:
            self._target = None

    def bind_texture(self, unit: int, texture, sampler=None) -> None:
        """Put ``texture`` (and ``sampler``, or none) on ``unit`` unless already there."""
        bound = self._units.get(unit)
        if bound is not None and bound[0] is texture and bound[1] is sampler:
            return
        texture.use(unit)
        if sampler is not None:
            sampler.use(unit)
        elif bound is None or bound[1] is not None:
            # A sampler object on the unit (ours, or unknown after reset) would
            # override the texture's own filtering.
            texture.device.clear_samplers(unit, unit + 1)
        self._units[unit] = (texture, sampler)
        self.texture_binds += 1

    def forget_texture(self, texture) -> None:
        """Drop a released texture from the unit table."""
        for unit in [u for u, (t, _) in self._units.items() if t is texture]:
            del self._units[unit]

    def block_binding(self, name: str) -> int:
        """The binding point every program uses for uniform block ``name``."""
        binding = self._block_bindings.get(name)
        if binding is None:
            binding = self._block_bindings[name] = len(self._block_bindings)
        return binding

    def reset(self) -> None:
        """Forget all remembered state, after foreign code has touched GL."""
        self.current = None
        self._units.clear()
        self._target = None
        self._patch_vertices = None
