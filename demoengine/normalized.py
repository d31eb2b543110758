"""glTF's normalized integers (KHR mesh quantization, vertex colours, skin
weights, animation outputs) as the fractions they stand for: c / max for
unsigned types, max(c / max, -1) for signed ones. One rule, below every
layer that reads them (the gpu layer's fallback for types GL cannot
normalize, io's animation outputs, skin weights)."""

from __future__ import annotations

import numpy as np


def to_fractions(array: np.ndarray, dtype=np.float32) -> np.ndarray:
    """Integers of ``array`` as fractions in [0, 1] (unsigned) or [-1, 1] (signed), as ``dtype``."""
    info = np.iinfo(array.dtype)
    scaled = array.astype(dtype) / dtype(info.max)
    return np.maximum(scaled, dtype(-1.0)) if info.min < 0 else scaled
