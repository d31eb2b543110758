"""The OpenGL device: a context (headless through EGL, or one a window made),
what it can do, and the caches that belong to it.

Only the gpu layer touches moderngl; everything above holds a :class:`Device`.
"""

from __future__ import annotations

import ctypes
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import moderngl

from ..errors import DeviceError

#: The oldest OpenGL the engine runs on: 4.1 core is what macOS offers, and it
#: has everything the demos need but tessellation (4.0) is already there.
MIN_GL_VERSION = (4, 1)

_DEFAULT_EGL = "libEGL.so.1"
_DEFAULT_GL = "libGL.so.1"

_INSTALL_HINT = ("on Debian or Ubuntu: apt install libegl1 libgl1-mesa-dri "
                 "(Mesa's EGL and drivers, llvmpipe included); with an NVIDIA GPU, the "
                 "NVIDIA driver provides libEGL_nvidia")


@dataclass(frozen=True)
class Capabilities:
    """What the context offers, read once when the device is made."""

    gl_version: tuple[int, int]
    vendor: str
    renderer: str
    max_texture_size: int
    max_renderbuffer_size: int
    max_viewport_dims: tuple[int, int]
    max_3d_texture_size: int
    max_cube_map_size: int
    max_array_layers: int
    max_samples: int
    max_texture_units: int
    max_color_attachments: int
    max_anisotropy: float
    max_uniform_block_size: int
    uniform_buffer_offset_alignment: int
    tessellation: bool
    compute: bool
    timer_query: bool

    @property
    def is_software(self) -> bool:
        """Whether this is a CPU rasterizer (llvmpipe, softpipe, swrast)."""
        name = self.renderer.lower()
        return any(word in name for word in ("llvmpipe", "softpipe", "swrast", "software"))

    @property
    def tessellation_vertex_budget(self) -> int | None:
        """The tessellated vertices one draw may make before the driver drops
        the rest, where it does (Mesa's llvmpipe keeps some 50,000 of each
        4,096 patches' output); None where a draw may make any number."""
        return LLVMPIPE_TESSELLATION_BUDGET if "llvmpipe" in self.renderer.lower() else None

    def usable_samples(self, requested: int) -> int:
        """The most samples per pixel, at most ``requested``, a target can have here: a power of two
        (GL drivers and moderngl take no other counts) no higher than ``max_samples``; 0 for none."""
        top = min(int(requested), self.max_samples)
        return 0 if top < 1 else 1 << (top.bit_length() - 1)

    @property
    def max_image_size(self) -> tuple[int, int]:
        """The largest (width, height) a frame can have here: the smallest of
        the texture, renderbuffer and viewport limits."""
        side = min(self.max_texture_size, self.max_renderbuffer_size)
        return min(side, self.max_viewport_dims[0]), min(side, self.max_viewport_dims[1])

    def as_dict(self) -> dict[str, Any]:
        """The capabilities as plain data, for printing or JSON."""
        return {
            "gl_version": f"{self.gl_version[0]}.{self.gl_version[1]}",
            "vendor": self.vendor,
            "renderer": self.renderer,
            "max_texture_size": self.max_texture_size,
            "max_renderbuffer_size": self.max_renderbuffer_size,
            "max_viewport_dims": list(self.max_viewport_dims),
            "max_3d_texture_size": self.max_3d_texture_size,
            "max_cube_map_size": self.max_cube_map_size,
            "max_array_layers": self.max_array_layers,
            "max_samples": self.max_samples,
            "max_texture_units": self.max_texture_units,
            "max_color_attachments": self.max_color_attachments,
            "max_anisotropy": self.max_anisotropy,
            "max_uniform_block_size": self.max_uniform_block_size,
            "uniform_buffer_offset_alignment": self.uniform_buffer_offset_alignment,
            "tessellation": self.tessellation,
            "compute": self.compute,
            "timer_query": self.timer_query,
            "software": self.is_software,
        }


#: Tessellated vertices a draw is cut at on llvmpipe, well inside what it keeps (bench and tests found the losses).
LLVMPIPE_TESSELLATION_BUDGET = 32768


def _read_capabilities(ctx: moderngl.Context) -> Capabilities:
    info = ctx.info
    code = ctx.version_code
    major, minor = code // 100, (code % 100) // 10
    extensions = ctx.extensions
    return Capabilities(
        gl_version=(major, minor),
        vendor=str(info.get("GL_VENDOR", "")),
        renderer=str(info.get("GL_RENDERER", "")),
        max_texture_size=int(info.get("GL_MAX_TEXTURE_SIZE", 0)),
        max_renderbuffer_size=int(info.get("GL_MAX_RENDERBUFFER_SIZE", 0)),
        max_viewport_dims=tuple(int(v) for v in info.get("GL_MAX_VIEWPORT_DIMS", (0, 0))),
        max_3d_texture_size=int(info.get("GL_MAX_3D_TEXTURE_SIZE", 0)),
        max_cube_map_size=int(info.get("GL_MAX_CUBE_MAP_TEXTURE_SIZE", 0)),
        max_array_layers=int(info.get("GL_MAX_ARRAY_TEXTURE_LAYERS", 0)),
        max_samples=int(ctx.max_samples),
        max_texture_units=int(ctx.max_texture_units),
        max_color_attachments=int(info.get("GL_MAX_COLOR_ATTACHMENTS", 0)),
        max_anisotropy=float(ctx.max_anisotropy),
        max_uniform_block_size=int(info.get("GL_MAX_UNIFORM_BLOCK_SIZE", 16384)),
        uniform_buffer_offset_alignment=int(info.get("GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT", 256)),
        tessellation=code >= 400 or "GL_ARB_tessellation_shader" in extensions,
        compute=code >= 430 or "GL_ARB_compute_shader" in extensions,
        timer_query=code >= 330 or "GL_ARB_timer_query" in extensions,
    )


def _check_library(name: str, what: str) -> None:
    """Load a shared library by name, or say which package provides it."""
    try:
        ctypes.CDLL(name)
    except OSError as exc:
        raise DeviceError(f"cannot load {what} library {name!r} ({exc})",
                          hint=_INSTALL_HINT) from None


def _explain_failed_context(exc: Exception, min_version: tuple[int, int],
                             settings: dict[str, Any]) -> DeviceError:
    """Tell a driver that is too old from one that makes no context at all,
    by asking for the oldest core context EGL will give."""
    wanted = "%d.%d" % tuple(min_version)
    try:
        probe = moderngl.create_context(standalone=True, backend="egl", require=330, **settings)
    except Exception:
        return DeviceError(f"EGL could not make an OpenGL context ({exc})", hint=_INSTALL_HINT)
    found = probe.version_code
    renderer = probe.info.get("GL_RENDERER", "")
    probe.release()
    return DeviceError(
        f"{renderer!r} offers OpenGL {found // 100}.{(found % 100) // 10}, older than the "
        f"{wanted} core profile asked for ({exc})",
        hint="update the graphics driver, or use Mesa's llvmpipe (libgl1-mesa-dri)")


class Device:
    """An OpenGL context and the state that belongs to it.

    Make one with :meth:`headless` (EGL, no window) or :meth:`wrap` (a context
    that a window library already made). GL calls go to the thread's current
    context: see :meth:`make_current` when one thread holds several devices. The device owns the one
    :class:`~demoengine.gpu.state.StateCache` of its context and the
    :class:`~demoengine.gpu.program.ProgramCache` its programs come from.
    """

    def __init__(self, ctx: moderngl.Context, *, owns_context: bool,
                 min_version: tuple[int, int] = MIN_GL_VERSION):
        self._ctx = ctx
        self._owns_context = owns_context
        self.capabilities = _read_capabilities(ctx)
        if self.capabilities.gl_version < tuple(min_version):
            found = "%d.%d" % self.capabilities.gl_version
            if owns_context:
                ctx.release()
            raise DeviceError(
                f"OpenGL {found} from {self.capabilities.renderer!r} is older than the "
                f"{min_version[0]}.{min_version[1]} core profile the engine needs",
                hint="update the graphics driver, or use Mesa's llvmpipe (libgl1-mesa-dri)")
        # The ordering is deliberate: the caches import this module.
        from .program import ProgramCache
        from .shader_source import ShaderLibrary
        from .state import StateCache
        self.state = StateCache(self)
        self.shaders = ShaderLibrary()
        self.programs = ProgramCache(self, self.shaders)
        self._released = False
        self._timer_warmed = False
        #: Bytes written into buffers and textures from the CPU since the device was made (what a frame
        #: uploads is the difference; uniforms set one by one are not counted).
        self.uploaded_bytes = 0

    @property
    def gl(self) -> moderngl.Context:
        """The moderngl context itself: for the gpu layer's modules, and for
        bare moderngl code run beside the engine (benchmarks). Code that
        changes GL state through it must call ``state.reset()`` after."""
        return self._ctx

    def timer_query(self):
        """A GL_TIME_ELAPSED query object. Mesa's llvmpipe answers a context's
        very first timer query with a saturated value, so the first call
        spends one query first."""
        if not self._timer_warmed:
            warm = self._ctx.query(time=True)
            with warm:
                pass
            _ = warm.elapsed
            self._timer_warmed = True
        return self._ctx.query(time=True)

    @contextmanager
    def lines(self):
        """Inside, triangles are drawn as their edges only (GL's polygon mode
        LINE): a wireframe view of what is drawn."""
        self._ctx.wireframe = True
        try:
            yield
        finally:
            self._ctx.wireframe = False

    @classmethod
    def headless(cls, *, min_version: tuple[int, int] = MIN_GL_VERSION,
                 egl_library: str | None = None, gl_library: str | None = None,
                 device_index: int | None = None) -> "Device":
        """Make an offscreen context through EGL (no display needed).

        ``egl_library`` and ``gl_library`` name the shared libraries to load
        (defaults ``libEGL.so.1`` and ``libGL.so.1``); ``device_index`` picks a
        GPU on a machine with several (EGL device enumeration).
        """
        egl = egl_library or _DEFAULT_EGL
        gl = gl_library or _DEFAULT_GL
        _check_library(egl, "the EGL")
        _check_library(gl, "the OpenGL")
        settings: dict[str, Any] = {"libegl": egl, "libgl": gl}
        if device_index is not None:
            settings["device_index"] = int(device_index)
        require = min_version[0] * 100 + min_version[1] * 10
        try:
            ctx = moderngl.create_context(standalone=True, backend="egl", require=require, **settings)
        except Exception as exc:  # glcontext raises bare Exception for every failure
            raise _explain_failed_context(exc, min_version, settings) from None
        return cls(ctx, owns_context=True, min_version=min_version)

    @classmethod
    def wrap(cls, context: Any, *, min_version: tuple[int, int] = MIN_GL_VERSION) -> "Device":
        """Use a moderngl context that a window library (moderngl-window) made.

        The window keeps owning the context: releasing the device leaves it alive.
        """
        if not isinstance(context, moderngl.Context):
            raise DeviceError(f"Device.wrap needs a moderngl.Context, got {type(context).__name__}")
        return cls(context, owns_context=False, min_version=min_version)

    def make_current(self) -> None:
        """Make this device's context the current one on this thread. Making a
        device makes it current; with several devices on one thread, call this
        before using one after another was made or released."""
        self._ctx.__enter__()

    def gl_error(self) -> str | None:
        """The GL error flag's name (clearing it), or None when there is none;
        a debugging aid: the engine checks it after every test."""
        error = self._ctx.error
        return None if error == "GL_NO_ERROR" else error

    def finish(self) -> None:
        """Wait until the GPU has done all submitted work (for timing)."""
        self._ctx.finish()

    def clear_samplers(self, first: int = 0, last: int = -1) -> None:
        """Unbind sampler objects from texture units, so textures use their own filtering."""
        self._ctx.clear_samplers(first, last)

    @property
    def released(self) -> bool:
        """Whether :meth:`release` has been called."""
        return self._released

    def release(self) -> None:
        """Free the programs and, when the device made it, the context."""
        if self._released:
            return
        self._released = True
        self.programs.clear()
        if self._owns_context:
            self._ctx.release()

    def __enter__(self) -> "Device":
        return self

    def __exit__(self, *exc) -> None:
        self.release()
