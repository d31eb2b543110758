"""What a loader will accept: the allocation limit and whether URIs may leave
the asset's folder."""

from __future__ import annotations

from dataclasses import dataclass

#: The default limit on bytes a file may make the loader allocate.
DEFAULT_MAX_BYTES = 2 * 1024 ** 3


@dataclass(frozen=True)
class LoadOptions:
    """``max_bytes``: no buffer, accessor or image may need more (the sum of
    the buffers neither). ``allow_outside``: let URIs reach outside the
    asset's folder (``..``, absolute paths, ``file:``); off by default, so a
    downloaded file cannot read the machine's other files."""

    max_bytes: int = DEFAULT_MAX_BYTES
    allow_outside: bool = False
