"""DEMOENGINE_subdivision: a primitive's subdivision control mesh (its
polygons, creases and corners) and how it is refined: scheme, boundary
rule, level, adaptive tessellation, and data one value a face corner
(``faceVarying``: a colour a face, texture coordinates with seams) (docs/scene-format.md)."""

from __future__ import annotations

import numpy as np

from ...scene import SubdivisionSurface
from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A Primitive's ``subdivision``: the control mesh from its accessors."""
    doc = reader.doc

    def accessor(key, required=True):
        if key not in value:
            if required:
                raise doc.error(f"{pointer}/{key}", "a required property is missing")
            return None
        return reader.buffers.accessor(doc.reference(value[key], f"{pointer}/{key}", "accessors"))

    def optional(key, empty):
        found = accessor(key, False)
        return empty if found is None else found

    corners = doc.get(value, "faceVarying", pointer, dict, {})
    face_varying = {name: reader.buffers.accessor(doc.reference(index, f"{pointer}/faceVarying/{name}", "accessors"))
                    for name, index in corners.items()}
    fields["subdivision"] = reader.wrap(pointer, lambda: SubdivisionSurface(
        accessor("faceCounts"), accessor("faceIndices"),
        edge_creases=optional("edgeCreases", np.zeros((0, 2))), edge_sharpness=optional("edgeSharpness", np.zeros(0)),
        vertex_creases=optional("vertexCreases", np.zeros(0)),
        vertex_sharpness=optional("vertexSharpness", np.zeros(0)),
        scheme=doc.get(value, "scheme", pointer, str, "catmull_clark"),
        boundary=doc.get(value, "boundary", pointer, str, "edge_only"),
        level=doc.integer(value, "level", pointer, 2, maximum=8),
        adaptive=doc.get(value, "adaptive", pointer, bool, False), face_varying=face_varying))


def write(writer, primitive) -> dict | None:
    """The control mesh as accessors, with its refinement settings."""
    surface = primitive.subdivision
    if surface is None:
        return None
    add = writer.buffers.add
    value = {"faceCounts": add(surface.face_counts), "faceIndices": add(surface.face_indices),
             "scheme": surface.scheme, "boundary": surface.boundary, "level": int(surface.level),
             "adaptive": bool(surface.adaptive)}
    if len(surface.edge_creases):
        value["edgeCreases"], value["edgeSharpness"] = add(surface.edge_creases), add(surface.edge_sharpness)
    if len(surface.vertex_creases):
        value["vertexCreases"], value["vertexSharpness"] = add(surface.vertex_creases), add(surface.vertex_sharpness)
    if surface.face_varying:
        value["faceVarying"] = {name: add(values) for name, values in surface.face_varying.items()}
    return value


EXTENSION = register_extension(GltfExtension("DEMOENGINE_subdivision", "primitive", read, write,
                                             doc="a Catmull-Clark control mesh with creases and corners"))
