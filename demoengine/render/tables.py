"""Lookup tables a renderer makes once and every program may sample: the
split-sum BRDF table, the seed's normalization cube, the pre-integrated
skin scattering. Each is registered under the sampler uniform that reads it
and built on a device the first time a drawn program declares that uniform,
so a frame that samples none of them costs nothing."""

from __future__ import annotations

from typing import Callable

from ..gpu import Device, SamplerState, Texture2D
from ..gpu.compute import require_compute

#: Builders by sampler uniform: device -> texture.
TABLES: dict[str, Callable[[Device], object]] = {}


def register_table(uniform: str, build: Callable[[Device], object]) -> None:
    """Make ``build(device)`` the texture bound to sampler ``uniform`` wherever a program declares it."""
    TABLES[uniform] = build


def computed_table(device: Device, what: str, shader: str, size: tuple[int, int], texture_format: str, label: str,
                   **uniforms) -> Texture2D:
    """``what`` (named in the error a device without compute shaders gets): a
    2D table filled by a compute stage (8 x 8 work groups writing image unit
    0), sampled linearly and clamped, without mips; ``uniforms`` are set first."""
    require_compute(device, what)
    table = Texture2D(device, size, texture_format, label=label)
    table.set_sampling(SamplerState(mipmap=None, wrap="clamp"))
    program = device.programs.compute(shader)
    program.bind_image(0, table, 0)
    for name, value in uniforms.items():
        program.set(name, value)
    program.run((size[0] + 7) // 8, (size[1] + 7) // 8)
    return table


class LookupTables:
    """One device's built tables, each made on first use and freed with the renderer."""

    def __init__(self, device: Device):
        self.device = device
        self._built: dict[str, object] = {}

    def get(self, uniform: str):
        """The table read through sampler ``uniform``, built now if it was not."""
        table = self._built.get(uniform)
        if table is None:
            table = self._built[uniform] = TABLES[uniform](self.device)
        return table

    @property
    def built(self) -> tuple[str, ...]:
        """The uniforms whose tables exist."""
        return tuple(self._built)

    def release(self) -> None:
        """Free every table built."""
        for table in self._built.values():
            table.release()
        self._built.clear()
