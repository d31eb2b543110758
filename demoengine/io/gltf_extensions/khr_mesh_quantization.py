"""KHR_mesh_quantization: vertex attributes stored as 8- and 16-bit
integers (normalized or standing for their values) where core glTF asks
for floats. The reader keeps them compact (a primitive records which are
normalized; the GPU reads them as stored); the writer requires the
extension exactly when an attribute's type is outside core glTF's."""

from __future__ import annotations

import numpy as np

from .registry import GltfExtension, register_extension

NAME = "KHR_mesh_quantization"
_FLOAT = (np.dtype(np.float32), False)
_NORMALIZED_SMALL = ((np.dtype(np.uint8), True), (np.dtype(np.uint16), True))
#: What core glTF 2.0 allows for each attribute: (component type, normalized) pairs.
CORE_TYPES = {"POSITION": (_FLOAT,), "NORMAL": (_FLOAT,), "TANGENT": (_FLOAT,),
              "TEXCOORD": (_FLOAT,) + _NORMALIZED_SMALL, "COLOR": (_FLOAT,) + _NORMALIZED_SMALL,
              "WEIGHTS": (_FLOAT,) + _NORMALIZED_SMALL,
              "JOINTS": ((np.dtype(np.uint8), False), (np.dtype(np.uint16), False))}


def needs_quantization(name: str, array: np.ndarray, normalized: bool) -> bool:
    """Whether attribute ``name`` stored as ``array`` (``normalized`` or not) is outside core glTF."""
    kind = name.split("_")[0] if not name.startswith("_") else None
    allowed = CORE_TYPES.get(kind)
    return allowed is not None and (array.dtype.newbyteorder("="), bool(normalized)) not in allowed


EXTENSION = register_extension(GltfExtension(
    NAME, "primitive", handled_by="io/gltf_read.py (_primitive: accessors' normalized flags) and gltf_write.py "
    "(primitive: required where needs_quantization says), scene/mesh.py (Primitive.normalized, values)",
    doc="8- and 16-bit integer positions, normals, tangents and texture coordinates"))
