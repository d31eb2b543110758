"""Pre-integrated skin scattering (Penner and Borshukov 2011): the table of
the light a curved surface scatters by its normal's angle to the light and
its curvature, integrated on the GPU from skin's diffusion profile
(``shaders/skin/``), made once per device when a skin program first reads it."""

from __future__ import annotations

from ..gpu import Device, Texture2D
from .tables import computed_table, register_table

#: Columns (n.l from -1 to 1) and rows (sqrt of curvature / 1 mm^-1) of the table.
SCATTERING_TABLE_SIZE = (128, 64)
#: Midpoint steps of the ring integral per texel.
SCATTERING_STEPS = 1024


def scattering_table(device: Device) -> Texture2D:
    """The pre-integrated scattering table (rgba16f): rgb is the light per unit illuminance a point
    receives, by n.l (across) and curvature (down; ``skin/profile.glsl`` gives the mapping)."""
    return computed_table(device, "the pre-integrated skin table", "skin/scattering_lut.comp.glsl",
                          SCATTERING_TABLE_SIZE, "rgba16f", "skin-scattering", u_size=SCATTERING_TABLE_SIZE,
                          u_steps=SCATTERING_STEPS)


register_table("u_skin_scattering", scattering_table)
