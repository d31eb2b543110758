"""EXT_mesh_gpu_instancing: one node drawing its mesh at many transforms
(TRANSLATION, ROTATION, SCALE accessors, each instance's T * R * S after
the node's own). The node's instances become child nodes sharing its mesh,
one each, which the renderer draws as one instanced batch as it does every
group of nodes sharing a mesh and material. Written back, the instances
are those child nodes (the same scene, without the extension)."""

from __future__ import annotations

import numpy as np

from ...geometry.transforms import compose_trs
from .registry import GltfExtension, register_extension

NAME = "EXT_mesh_gpu_instancing"
#: The instance attributes, their widths and the value each takes when absent.
_ATTRIBUTES = {"TRANSLATION": (3, (0.0, 0.0, 0.0)), "ROTATION": (4, (0.0, 0.0, 0.0, 1.0)),
               "SCALE": (3, (1.0, 1.0, 1.0))}


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """The instances' local matrices (N, 4, 4), as the node field ``instance_matrices`` the reader's node
    builder turns into child nodes."""
    doc = reader.doc
    attributes = doc.get(value, "attributes", pointer, dict)
    if fields["mesh"] is None:
        raise doc.error(pointer, "instancing needs a node with a mesh")
    if fields["skin"] is not None:
        raise doc.error(pointer, "instances of a skinned mesh are not drawn",
                        hint="instance the mesh on a node without a skin")
    arrays, count = {}, None
    for name, accessor in attributes.items():
        if name not in _ATTRIBUTES:
            continue  # custom attributes (_FEATURE_ID_0 ...) carry nothing the engine draws
        array = reader.buffers.accessor(doc.reference(accessor, f"{pointer}/attributes/{name}", "accessors"),
                                        normalize=True)
        width = _ATTRIBUTES[name][0]
        if array.ndim != 2 or array.shape[1] != width:
            raise doc.error(f"{pointer}/attributes/{name}", f"{name} needs VEC{width} elements")
        if count is not None and len(array) != count:
            raise doc.error(f"{pointer}/attributes/{name}", f"{len(array)} instances where another attribute has "
                            f"{count}", hint="every instance attribute has the same count")
        arrays[name], count = array.astype(np.float64), len(array)
    if count is None:
        raise doc.error(f"{pointer}/attributes", "no TRANSLATION, ROTATION or SCALE attribute")
    full = {name: arrays.get(name, np.tile(default, (count, 1))) for name, (_, default) in _ATTRIBUTES.items()}
    lengths = np.linalg.norm(full["ROTATION"], axis=1)
    if np.any(lengths == 0):
        raise doc.error(f"{pointer}/attributes/ROTATION", "an instance's quaternion has zero length")
    reader.budget.charge(count * 600, pointer, f"{count} instance nodes")  # a Node and its matrices each
    fields["instance_matrices"] = compose_trs(full["TRANSLATION"], full["ROTATION"] / lengths[:, None],
                                              full["SCALE"])


def write(writer, node) -> dict | None:
    """Nothing: instances read from a file are child nodes, written as nodes."""
    return None


EXTENSION = register_extension(GltfExtension(NAME, "node", read, write,
                                             doc="a mesh drawn at many transforms, drawn as one instanced batch"))
