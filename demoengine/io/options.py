"""What a loader will accept: the allocation limit and whether URIs may leave
the asset's folder; and which of a USD stage's purposes it draws."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError

#: The default limit on bytes a file may make the loader allocate.
DEFAULT_MAX_BYTES = 2 * 1024 ** 3


@dataclass(frozen=True)
class LoadOptions:
    """``max_bytes``: no buffer, accessor or image may need more (the sum of
    the buffers neither). ``allow_outside``: let URIs reach outside the
    asset's folder (``..``, absolute paths, ``file:``); off by default, so a
    downloaded file cannot read the machine's other files. ``purpose``: which
    of a USD stage's prims of a purpose are drawn beside those of none:
    ``"render"`` (the final geometry, by default) or ``"proxy"`` (its
    stand-ins); guides never are."""

    max_bytes: int = DEFAULT_MAX_BYTES
    allow_outside: bool = False
    purpose: str = "render"

    def __post_init__(self):
        if self.purpose not in PURPOSES:
            raise ConfigError(f"load purpose {self.purpose!r} is not one of {PURPOSES}")


#: The USD purposes a load may draw (beside the prims of no purpose).
PURPOSES = ("render", "proxy")
