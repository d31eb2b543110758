"""KHR_draco_mesh_compression: a primitive's attributes and indices held
in one Draco bitstream, decoded by DracoPy (Google's Draco decoder; the
``compression`` extra). The primitive's accessors keep their counts and
types (the decoded data is cast to them); a file whose accessors also
have buffer views carries uncompressed fallback data, which is read, and
the missing decoder said once, when DracoPy is not installed.

Written back (a primitive whose ``compression`` is ``"draco"``), its
POSITION, NORMAL and TEXCOORD_0 and its triangles go into a Draco stream in
their order (so morph targets, skins and the other attributes stay plain
accessors beside it, as the extension allows), quantized to 14, 10 and 12
bits: finer than gltf-pipeline's defaults, so a round trip does not show."""

from __future__ import annotations

import numpy as np

from .registry import GltfExtension, register_extension

NAME = "KHR_draco_mesh_compression"
#: What the written stream holds, by glTF name: Draco's attribute type (0 position, 1 normal, 3 texture
#: coordinate) and the quantization bits.
STREAM = {"POSITION": (0, 14), "NORMAL": (1, 10), "TEXCOORD_0": (3, 12)}


def decoder():
    """DracoPy's module, or None where it is not installed."""
    try:
        import DracoPy
    except ImportError:
        return None
    return DracoPy


def decoded_primitive(reader, primitive: dict, pointer: str) -> tuple[dict, np.ndarray | None] | None:
    """The attributes (by glTF name) and indices a Draco-compressed primitive's bitstream holds, cast to its
    accessors' types; None where DracoPy is missing and the accessors' fallback data is to be read."""
    doc = reader.doc
    ext_pointer = f"{pointer}/extensions/{NAME}"
    value = doc.get(doc.get(primitive, "extensions", pointer, dict), NAME, f"{pointer}/extensions", dict)
    draco = decoder()
    if draco is None:
        accessors = [doc.array("accessors")[i] for i in _accessor_indices(doc, primitive, pointer)]
        if NAME in doc.get(doc.json, "extensionsRequired", "", list, []) or \
                any("bufferView" not in a for a in accessors):
            raise doc.error(ext_pointer, "the primitive is Draco-compressed, and DracoPy is not installed",
                            hint="pip install 'demoengine[compression]'")
        reader.warn_once(NAME, ext_pointer, "DracoPy is not installed: Draco-compressed primitives use their "
                         "fallback data (pip install 'demoengine[compression]')")
        return None
    names = doc.get(value, "attributes", ext_pointer, dict)
    data, _ = reader.buffers.view(doc.index(value, "bufferView", ext_pointer, "bufferViews"))
    expected = {name: _layout(doc, primitive, name, pointer) for name in names}
    reader.budget.charge(sum(count * int(np.prod(shape)) * dtype.itemsize for count, shape, dtype in
                             expected.values()), ext_pointer, "the decoded Draco attributes")
    try:
        mesh = draco.decode(bytes(data))
    except Exception as exc:  # DracoPy raises its own and ValueError for corrupt streams
        raise doc.error(ext_pointer, f"Draco cannot decode the bitstream ({exc})",
                        hint="the data is corrupt or not Draco; re-export the file") from None
    by_id = {a["unique_id"]: a for a in mesh.attributes}
    attributes = {}
    for name, unique_id in names.items():
        if unique_id not in by_id:
            raise doc.error(f"{ext_pointer}/attributes/{name}", f"the bitstream has no attribute {unique_id}",
                            hint=f"it holds {sorted(by_id)}")
        count, shape, dtype = expected[name]
        array = np.asarray(by_id[unique_id]["data"])
        if len(array) != count or array.size != count * int(np.prod(shape)):
            raise doc.error(f"{ext_pointer}/attributes/{name}", f"decodes to {array.shape}, where the accessor "
                            f"says {(count,) + shape}")
        attributes[name] = array.reshape((count,) + shape).astype(dtype)
    return attributes, _indices(doc, primitive, pointer, ext_pointer, mesh)


def encoded_primitive(primitive) -> tuple[bytes, dict[str, int]] | None:
    """The Draco stream of a primitive's POSITION, NORMAL and TEXCOORD_0 and its triangles (or points),
    vertex order kept, and the stream's attribute id of each name; None where it cannot hold it (other
    modes, a stream that would not keep the vertex count)."""
    draco = decoder()
    if primitive.mode not in ("triangles", "points") or (primitive.mode == "points" and primitive.indices is not None):
        return None  # a point cloud's stream has no indices
    count = primitive.vertex_count
    arrays = {name: primitive.values(name).astype(np.float64) for name in STREAM if name in primitive.attributes}
    faces = None
    if primitive.mode == "triangles":
        faces = primitive.indices if primitive.indices is not None else np.arange(count)
        faces = np.asarray(faces, np.uint32).reshape(-1, 3)
    data = draco.encode(arrays["POSITION"], faces, quantization_bits=STREAM["POSITION"][1], compression_level=7,
                        preserve_order=True, normals=arrays.get("NORMAL"), tex_coord=arrays.get("TEXCOORD_0"),
                        normal_quantization_bits=STREAM["NORMAL"][1],
                        tex_coord_quantization_bits=STREAM["TEXCOORD_0"][1])
    decoded = draco.decode(data)
    ids = {a["attribute_type"]: a["unique_id"] for a in decoded.attributes}
    if len(decoded.points) != count or (faces is not None and np.asarray(decoded.faces).size != faces.size):
        return None
    return bytes(data), {name: ids[STREAM[name][0]] for name in arrays}


def _indices(doc, primitive: dict, pointer: str, ext_pointer: str, mesh) -> np.ndarray | None:
    if "indices" not in primitive:
        return None
    count, _, dtype = _layout(doc, primitive, None, pointer)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))))
    if faces.size != count:
        raise doc.error(ext_pointer, f"decodes to {faces.size} indices, where the accessor says {count}")
    return faces.reshape(-1).astype(dtype)


def _accessor_indices(doc, primitive: dict, pointer: str) -> list[int]:
    listed = list(doc.get(primitive, "attributes", pointer, dict).values())
    if "indices" in primitive:
        listed.append(primitive["indices"])
    return [doc.reference(a, pointer, "accessors") for a in listed]


def _layout(doc, primitive: dict, name: str | None, pointer: str) -> tuple[int, tuple, np.dtype]:
    """(count, element shape, dtype) of the accessor of attribute ``name`` (None: the indices)."""
    from ..accessors import COMPONENT_TYPES, TYPE_SHAPES  # accessors imports this package
    if name is None:
        index = doc.index(primitive, "indices", pointer, "accessors")
    else:
        attributes = doc.get(primitive, "attributes", pointer, dict)
        if name not in attributes:
            raise doc.error(f"{pointer}/extensions/{NAME}/attributes/{name}", "names an attribute the primitive "
                            "does not have")
        index = doc.reference(attributes[name], f"{pointer}/attributes/{name}", "accessors")
    accessor = doc.array("accessors")[index]
    component = COMPONENT_TYPES.get(accessor.get("componentType"))
    shape = TYPE_SHAPES.get(accessor.get("type"))
    if component is None or shape is None or len(shape) != 1:
        raise doc.error(f"/accessors/{index}", "a Draco attribute's accessor needs a glTF component type and a "
                        "SCALAR or vector type")
    return doc.integer(accessor, "count", f"/accessors/{index}", minimum=1), \
        (() if shape == (1,) else shape), component.newbyteorder("=")


EXTENSION = register_extension(GltfExtension(
    NAME, "primitive", handled_by="io/gltf_read.py (_primitive), decoding with this module",
    doc="Draco-compressed geometry"))
