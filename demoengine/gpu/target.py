"""Render targets: several colour attachments, a depth attachment, optional
multisampling with resolve, resize, and readback to NumPy."""

from __future__ import annotations

import weakref
from typing import Sequence

import moderngl
import numpy as np

from ..errors import AllocationError, ConfigError
from .device import Device
from .formats import texture_format
from .textures import Texture2D


class RenderTarget:
    """An offscreen framebuffer.

    ``color`` lists one format per colour attachment (``layout(location = i)``
    in the fragment shader writes attachment ``i``); ``depth`` is a depth
    format or None. With ``samples > 0`` drawing goes to multisampled
    attachments and :meth:`resolve` (done by every read) averages them into
    the single-sample textures in ``color_textures`` and ``depth_texture``,
    which later passes sample. ``depth_of`` draws with another target's depth
    attachment (its size and samples; ``depth`` must then be None): a pass
    that accumulates into colour targets of its own while testing against a
    scene's depth (order-independent transparency). The other target owns
    that depth, so it must outlive this one and not be resized under it.
    """

    def __init__(self, device: Device, size: tuple[int, int], color: Sequence[str] = ("rgba8",),
                 depth: str | None = "depth24", *, samples: int = 0, label: str | None = None,
                 depth_of: "RenderTarget | None" = None):
        if depth_of is not None:
            if depth is not None or depth_of.depth_format is None:
                raise ConfigError("a target drawing with another's depth declares none of its own, and the "
                                  "other must have one")
            if tuple(size) != depth_of.size or samples != depth_of.samples:
                raise ConfigError(f"a target of {tuple(size)} x{samples} cannot share the depth of one of "
                                  f"{depth_of.size} x{depth_of.samples}")
        self._depth_of = depth_of
        if not color and depth is None and depth_of is None:
            raise ConfigError("a render target needs a colour or a depth attachment")
        if len(color) > max(1, device.capabilities.max_color_attachments):
            raise ConfigError(f"{len(color)} colour attachments asked for, the device offers "
                              f"{device.capabilities.max_color_attachments}")
        self.device = device
        self.color_formats = tuple(color)
        self.depth_format = depth
        self.samples = int(samples)
        self.label = label or ""
        self._build(size)

    def _build(self, size: tuple[int, int]) -> None:
        try:
            self._allocate(size)
        except moderngl.Error as exc:  # the driver's allocation failed: an incomplete framebuffer
            for texture in self._made:
                texture.release()
            self._framebuffer = self._resolve_framebuffer = self.depth_texture = self._draw_depth = None
            self.color_textures, self._draw_attachments = [], []  # nothing left to release
            formats = ", ".join(self.color_formats + ((self.depth_format,) if self.depth_format else ()))
            raise AllocationError(f"the device could not allocate a {size[0]}x{size[1]} target of {formats} with "
                                  f"{self.samples} samples per pixel ({exc})",
                                  hint="draw it smaller, or with fewer samples (--msaa)") from None

    def _allocate(self, size: tuple[int, int]) -> None:
        device = self.device
        self.size = (int(size[0]), int(size[1]))
        name = self.label or "target"
        self._made = []  # what this allocation made, freed if a later step of it fails

        def texture(fmt, **options):
            self._made.append(Texture2D(device, self.size, fmt, **options))
            return self._made[-1]
        self.color_textures = [texture(fmt, label=f"{name}.color{i}", flip_on_read=True)
                               for i, fmt in enumerate(self.color_formats)]
        self.depth_texture = (texture(self.depth_format, label=f"{name}.depth", flip_on_read=True)
                              if self.depth_format else None)
        self._resolve_framebuffer = None
        if self.samples:
            self._draw_attachments = [texture(fmt, samples=self.samples) for fmt in self.color_formats]
            self._draw_depth = texture(self.depth_format, samples=self.samples) if self.depth_format else None
            self._resolve_framebuffer = self._framebuffer_of(self.color_textures, self.depth_texture)
        else:
            self._draw_attachments = self.color_textures
            self._draw_depth = self.depth_texture
        self._framebuffer = self._framebuffer_of(self._draw_attachments, self.draw_depth)

    def _framebuffer_of(self, colors, depth):
        return self.device.gl.framebuffer([t._tex for t in colors], depth._tex if depth else None)

    @property
    def width(self) -> int:
        """Width in pixels."""
        return self.size[0]

    @property
    def height(self) -> int:
        """Height in pixels."""
        return self.size[1]

    def use(self) -> None:
        """Make this the target of the following draws (through the state cache)."""
        self.device.state.use_target(self)

    @property
    def viewport(self) -> tuple[int, int, int, int]:
        """Where draws land: (x, y, width, height), y up from the bottom."""
        return tuple(self._framebuffer.viewport)

    @property
    def draw_depth(self):
        """The depth attachment draws test against (multisampled when the target is), or None."""
        return self._depth_of.draw_depth if self._depth_of is not None else self._draw_depth

    def set_viewport(self, viewport: tuple[int, int, int, int] | None = None) -> None:
        """Draw into (x, y, width, height) with y up from the bottom; None: the whole target."""
        self._framebuffer.viewport = viewport if viewport is not None else (0, 0, *self.size)

    @property
    def is_srgb(self) -> bool:
        """Whether the colour attachments store sRGB-encoded values (``srgba8``)."""
        return bool(self.color_formats) and all(texture_format(f).srgb for f in self.color_formats)

    @property
    def is_float(self) -> bool:
        """Whether the colour attachments store floating-point values (``rgba16f``, ``rgba32f``, ...):
        linear values beyond 1, as an HDR image keeps them."""
        return bool(self.color_formats) and all(texture_format(f).numpy.kind == "f" for f in self.color_formats)

    def clear(self, color: Sequence[float] = (0.0, 0.0, 0.0, 0.0), depth: float | None = 1.0, *,
              viewport: tuple[int, int, int, int] | None = None) -> None:
        """Clear every colour attachment to ``color`` and the depth to ``depth``
        (None: keep it; within ``viewport`` only, when given), whatever the
        current write masks are. An sRGB target's ``color`` is linear, stored
        encoded."""
        if self.is_srgb:
            color = _encoded_as_drawn(self.device, tuple(float(c) for c in color))
        self.use()
        fb = self._framebuffer
        masks = fb.depth_mask, fb.color_mask
        fb.depth_mask = depth is not None
        if len(self.color_formats) == 1:
            fb.color_mask = (True,) * 4
        elif self.color_formats:
            fb.color_mask = ((True,) * 4,) * len(self.color_formats)
        with self.device.state.srgb_write_off():  # drivers differ on whether clears encode
            fb.clear(*(float(c) for c in color), depth=1.0 if depth is None else depth, viewport=viewport)
        fb.depth_mask, fb.color_mask = masks
        fb.use()  # moderngl's clear left GL's masks open; use() puts the state's back

    def resolve(self) -> None:
        """Average the multisampled attachments into ``color_textures`` and
        ``depth_texture`` (no-op without multisampling)."""
        if self.samples:
            self.device.gl.copy_framebuffer(self._resolve_framebuffer, self._framebuffer)
            self.device.state.reset_target()

    def copy_to(self, framebuffer) -> None:
        """Copy the (resolved) colour into a moderngl framebuffer this layer does not own, of the
        same size: a window's, after drawing a frame here."""
        self.resolve()
        source = self._resolve_framebuffer if self.samples else self._framebuffer
        self.device.gl.copy_framebuffer(framebuffer, source)
        self.device.state.reset_target()

    def copy_into(self, other: "RenderTarget", region: tuple[int, int, int, int] | None = None) -> None:
        """Copy the (resolved) first colour attachment, or its ``region`` (x, y, width, height, y up),
        into ``other``'s: a single-sample target of that size and the same format. What is drawn so
        far, for a later pass to sample (transmission); a region is copied on the GPU through a pixel
        buffer."""
        x, y, width, height = region if region is not None else (0, 0, *self.size)
        if other.size != (width, height) or other.color_formats[:1] != self.color_formats[:1] or other.samples:
            raise ConfigError(f"cannot copy {width}x{height} pixels of {self.color_formats[:1]} into a {other.size} "
                              f"target of {other.color_formats[:1]} with {other.samples} samples",
                              hint="copy into a single-sample target of the region's size and format")
        if (width, height) == self.size:
            self.copy_to(other._framebuffer)
            return
        self.resolve()
        fmt = texture_format(self.color_formats[0])
        pixels = self.device.gl.buffer(reserve=width * height * fmt.bytes_per_texel)
        try:
            (self._resolve_framebuffer if self.samples else self._framebuffer).read_into(
                pixels, viewport=(x, y, width, height), components=fmt.components, dtype=fmt.dtype)
            other.color_textures[0]._tex.write(pixels)
        finally:
            pixels.release()
        self.device.state.reset_target()

    def read(self, attachment: int = 0) -> np.ndarray:
        """A colour attachment as (rows, columns, channels), top row first, in
        the attachment's format (uint8 for 8-bit, float16 or float32)."""
        if not 0 <= attachment < len(self.color_textures):
            raise ConfigError(f"attachment {attachment} is outside 0..{len(self.color_textures) - 1}")
        self.resolve()
        return self.color_textures[attachment].read()

    def read_elements(self, attachment: int, count: int) -> np.ndarray:
        """The first ``count`` texels of a colour attachment in drawing order,
        (count, channels): row by row from the bottom, as a pass that puts
        element i at texel (i % width, i // width) writes them (one vertex a
        texel, for reading back what a vertex or tessellation stage made)."""
        texels = self.read(attachment)[::-1]  # read() gives the top row first
        return texels.reshape(-1, texels.shape[2] if texels.ndim == 3 else 1)[:count]

    def read_depth(self) -> np.ndarray:
        """The depth buffer as float32 (rows, columns) in [0, 1], top row first."""
        if self.depth_texture is None:
            raise ConfigError("this render target has no depth attachment")
        self.resolve()
        return self.depth_texture.read()

    def resize(self, size: tuple[int, int]) -> None:
        """Reallocate every attachment at a new size (contents are lost)."""
        if tuple(size) == self.size:
            return
        if self._depth_of is not None and tuple(size) != self._depth_of.size:
            raise ConfigError(f"this target draws with the depth of a {self._depth_of.size} target; "
                              f"it cannot be {tuple(size)}", hint="resize that target first")
        bound = self.device.state.target is self
        self.release()
        self._build(size)
        if bound:
            self.use()

    def release(self) -> None:
        """Free the attachments and framebuffers."""
        framebuffers = [fb for fb in (self._framebuffer, self._resolve_framebuffer) if fb is not None]
        self.device.state.release_target(self, framebuffers)
        for fb in framebuffers:
            fb.release()
        attachments = [*self.color_textures, *self._draw_attachments, self.depth_texture, self._draw_depth]
        for texture in {id(t): t for t in attachments if t is not None}.values():
            texture.release()


_ENCODED: "weakref.WeakKeyDictionary[Device, dict[tuple, tuple]]" = weakref.WeakKeyDictionary()


def _encoded_as_drawn(device: Device, color: tuple) -> tuple:
    """The stored values of a linear colour drawn into an sRGB target on this
    device, so that a clear and a draw of one colour store the same bytes
    (drivers encode draws with approximations of the sRGB curve: Mesa's
    llvmpipe is off by one level for some values). Measured once per colour
    with a 1x1 draw."""
    cache = _ENCODED.setdefault(device, {})
    stored = cache.get(color)
    if stored is None:
        from .fullscreen import FullscreenPass
        from .state import PipelineState
        probe = RenderTarget(device, (1, 1), color=("srgba8",), depth=None, label="srgb-probe")
        draw = FullscreenPass(device, "constant.frag.glsl",
                              state=PipelineState(depth_test=False, depth_write=False, cull="none", srgb_write=True))
        try:
            draw.draw(probe, params={"u_color": tuple(min(max(c, 0.0), 1.0) for c in color)})
            stored = cache[color] = tuple(float(v) / 255.0 for v in probe.read()[0, 0])
        finally:
            draw.release()
            probe.release()
    return stored
