"""The full-screen pass: one procedurally generated triangle that covers the
viewport, drawn with a fragment program. Post-processing is a chain of these."""

from __future__ import annotations

from typing import Mapping

from .device import Device
from .state import PipelineState

#: The vertex stage every full-screen pass shares; it writes ``v_uv`` in [0, 1]
#: with (0, 0) at the bottom-left, matching rendered textures' rows.
FULLSCREEN_VERTEX = "fullscreen.vert.glsl"

#: No depth, no culling, no blending: a post-processing pass overwrites.
FULLSCREEN_STATE = PipelineState(depth_test=False, depth_write=False, cull="none")


class FullscreenPass:
    """A fragment program run once per pixel of a target.

    The triangle comes from ``gl_VertexID`` alone, so no vertex buffer exists;
    the program comes from the device's cache, so passes that share a
    fragment file and defines share a program.
    """

    def __init__(self, device: Device, fragment: str, *, defines: Mapping[str, object] | None = None,
                 state: PipelineState = FULLSCREEN_STATE):
        from .buffers import VertexArray
        self.device = device
        self.program = device.programs.get(vertex=FULLSCREEN_VERTEX, fragment=fragment, defines=defines)
        self.state = state
        self._vertex_array = VertexArray(device, self.program, [])

    def draw(self, target, *, textures: Mapping[str, object] | None = None,
             params: Mapping[str, object] | None = None, skip_missing: bool = False) -> None:
        """Draw into ``target`` (a RenderTarget). ``textures`` maps sampler names
        to a texture or a (texture, sampler) pair; ``params`` maps uniform names
        to values; with ``skip_missing`` names that this permutation compiled
        out are ignored instead of raising."""
        target.use()
        self.device.state.apply(self.state)
        if params:
            self.program.update(params, skip_missing=skip_missing)
        for name, texture in (textures or {}).items():
            if skip_missing and not self.program.has(name):
                continue
            if isinstance(texture, tuple):
                self.program.bind_texture(name, *texture)
            else:
                self.program.bind_texture(name, texture)
        self._vertex_array.draw("triangles", count=3)

    def release(self) -> None:
        """Free the vertex array (the program stays in the device's cache)."""
        self._vertex_array.release()
