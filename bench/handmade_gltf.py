"""glTF files built by hand, byte by byte, independently of the engine's
writer: the tests' fixtures build on :class:`Builder` and :func:`glb`, and
:func:`compressed_mesh` writes one mesh as the compressing tools do
(KHR_mesh_quantization as glTF-Transform quantizes, Draco through
DracoPy's encoder, EXT_meshopt_compression through meshoptimizer's
encoder with its octahedral filter on the normals), for the tests and
bench/gltf_load.py."""

from __future__ import annotations

import ctypes
import json
import struct

import numpy as np

#: The variants :func:`compressed_mesh` writes.
VARIANTS = ("float", "quantized", "draco", "meshopt")
_FLOAT, _BYTE, _SHORT, _USHORT, _UINT = 5126, 5120, 5122, 5123, 5125


class Builder:
    """Appends arrays to one buffer and records views and accessors."""

    def __init__(self):
        self.data = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def _pad(self):
        while len(self.data) % 4:
            self.data.append(0)

    def view(self, payload: bytes, **fields) -> int:
        self._pad()
        self.views.append({"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload), **fields})
        self.data += payload
        return len(self.views) - 1

    def accessor(self, array, kind: str, component: int, *, view: int | None = None, offset: int = 0,
                 count: int | None = None, **fields) -> int:
        array = np.asarray(array)
        if view is None:
            view = self.view(array.tobytes())
        entry = {"bufferView": view, "byteOffset": offset, "componentType": component,
                 "count": int(count if count is not None else len(array)), "type": kind, **fields}
        self.accessors.append(entry)
        return len(self.accessors) - 1

    def described(self, kind: str, component: int, count: int, **fields) -> int:
        """An accessor without a view: its data is held elsewhere (a Draco bitstream)."""
        self.accessors.append({"componentType": component, "count": int(count), "type": kind, **fields})
        return len(self.accessors) - 1

    def document(self, extra: dict, uri: str | None = None) -> dict:
        self._pad()
        buffer = {"byteLength": len(self.data)}
        if uri is not None:
            buffer["uri"] = uri
        return {"asset": {"version": "2.0"}, "buffers": [buffer], "bufferViews": self.views,
                "accessors": self.accessors, **extra}


def glb(document: dict, binary: bytes) -> bytes:
    """A GLB container around a document and its BIN chunk."""
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    binary = bytes(binary) + b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


def padded(array: np.ndarray, stride: int) -> bytes:
    """Rows of ``array`` each padded with zeros to ``stride`` bytes (glTF's 4-byte vertex alignment)."""
    rows = np.ascontiguousarray(array).view(np.uint8).reshape(len(array), -1)
    out = np.zeros((len(array), stride), np.uint8)
    out[:, :rows.shape[1]] = rows
    return out.tobytes()


def compressed_mesh(positions, normals, texcoords, indices, variant: str, *, fallback: bool = False) -> bytes:
    """A .glb of one triangle mesh (float32 positions, unit normals, texture coordinates in [0, 1], and
    triangle indices) in ``variant``, one of :data:`VARIANTS`. ``fallback`` (Draco): the accessors also
    hold the decoded data, and the extension is used but not required, as viewers without Draco need."""
    if variant not in VARIANTS:
        raise ValueError(f"variant {variant!r} is not one of {VARIANTS}")
    positions, normals = np.asarray(positions, np.float32), np.asarray(normals, np.float32)
    texcoords, indices = np.asarray(texcoords, np.float32), np.asarray(indices, np.uint32).reshape(-1)
    b, node, used = Builder(), {"mesh": 0}, []
    if variant == "float":
        attributes = {"POSITION": b.accessor(positions, "VEC3", _FLOAT, **_bounds(positions)),
                      "NORMAL": b.accessor(normals, "VEC3", _FLOAT), "TEXCOORD_0": b.accessor(texcoords, "VEC2", _FLOAT)}
        primitive = {"attributes": attributes, "indices": b.accessor(indices, "SCALAR", _UINT)}
    elif variant == "quantized":
        primitive, node = _quantized(b, positions, normals, texcoords, indices), _dequantizing_node(positions)
        used = ["KHR_mesh_quantization"]
    elif variant == "draco":
        primitive, used = _draco(b, positions, normals, texcoords, indices, fallback), ["KHR_draco_mesh_compression"]
    else:
        primitive, placeholder = _meshopt(b, positions, normals, texcoords, indices)
        used = ["EXT_meshopt_compression", "KHR_mesh_quantization"]
    extra = {"scene": 0, "scenes": [{"nodes": [0]}], "nodes": [node], "meshes": [{"primitives": [primitive]}]}
    if used:
        extra.update(extensionsUsed=used, **({} if fallback else {"extensionsRequired": used}))
    document = b.document(extra)
    if variant == "meshopt":  # the placeholder buffer the compressed views point into
        document["buffers"].append({"byteLength": placeholder,
                                    "extensions": {"EXT_meshopt_compression": {"fallback": True}}})
    return glb(document, bytes(b.data))


def _bounds(array: np.ndarray) -> dict:
    return {"min": [float(v) for v in array.min(axis=0)], "max": [float(v) for v in array.max(axis=0)]}


def _dequantizing_node(positions: np.ndarray) -> dict:
    """The node that scales normalized int16 positions back (glTF-Transform's uniform quantization volume)."""
    low, high = positions.min(axis=0).astype(np.float64), positions.max(axis=0).astype(np.float64)
    centre, half = (low + high) / 2, float(np.max(high - low) / 2)
    return {"mesh": 0, "translation": centre.tolist(), "scale": [half] * 3}


def _quantized(b: Builder, positions, normals, texcoords, indices) -> dict:
    """POSITION as normalized int16 in the node's quantization volume, NORMAL as normalized int8,
    TEXCOORD_0 as normalized uint16."""
    node = _dequantizing_node(positions)
    unit = (positions - np.float32(node["translation"])) / np.float32(node["scale"][0])
    position = np.round(unit * 32767).astype(np.int16)
    normal = np.round(normals * 127).astype(np.int8)
    texcoord = np.round(texcoords * 65535).astype(np.uint16)
    attributes = {
        "POSITION": b.accessor(position, "VEC3", _SHORT, view=b.view(padded(position, 8), byteStride=8),
                               count=len(position), normalized=True, min=position.min(axis=0).tolist(),
                               max=position.max(axis=0).tolist()),
        "NORMAL": b.accessor(normal, "VEC3", _BYTE, view=b.view(padded(normal, 4), byteStride=4), count=len(normal),
                             normalized=True),
        "TEXCOORD_0": b.accessor(texcoord, "VEC2", _USHORT, normalized=True)}
    return {"attributes": attributes, "indices": b.accessor(indices, "SCALAR", _UINT)}


def _draco(b: Builder, positions, normals, texcoords, indices, fallback: bool) -> dict:
    """The mesh as one Draco bitstream (DracoPy's encoder; 14-bit positions, 10-bit normals, 12-bit texture
    coordinates, glTF-Transform's defaults); the accessors describe what it decodes to."""
    import DracoPy
    wide = [np.asarray(a, np.float64) for a in (positions, normals, texcoords)]  # DracoPy asks for float64
    encoded = DracoPy.encode(wide[0], indices.reshape(-1, 3), quantization_bits=14, compression_level=7,
                             normals=wide[1], normal_quantization_bits=10, tex_coord=wide[2],
                             tex_coord_quantization_bits=12)
    decoded = DracoPy.decode(encoded)  # the encoder does not say which unique ids it gave
    ids = {a["attribute_type"]: a["unique_id"] for a in decoded.attributes}
    points, faces = np.asarray(decoded.points, np.float32), np.asarray(decoded.faces, np.uint32).reshape(-1)
    arrays = {"POSITION": points, "NORMAL": np.asarray(decoded.normals, np.float32),
              "TEXCOORD_0": np.asarray(decoded.tex_coord, np.float32)}
    kinds = {"POSITION": "VEC3", "NORMAL": "VEC3", "TEXCOORD_0": "VEC2"}
    bounds = {"POSITION": _bounds(points)}
    if fallback:
        attributes = {n: b.accessor(a, kinds[n], _FLOAT, **bounds.get(n, {})) for n, a in arrays.items()}
        index = b.accessor(faces, "SCALAR", _UINT)
    else:
        attributes = {n: b.described(kinds[n], _FLOAT, len(a), **bounds.get(n, {})) for n, a in arrays.items()}
        index = b.described("SCALAR", _UINT, len(faces))
    extension = {"bufferView": b.view(encoded), "attributes": {"POSITION": ids[0], "NORMAL": ids[1],
                                                                 "TEXCOORD_0": ids[3]}}
    return {"attributes": attributes, "indices": index,
            "extensions": {"KHR_draco_mesh_compression": extension}}


def _meshopt(b: Builder, positions, normals, texcoords, indices) -> tuple[dict, int]:
    """The primitive, every view compressed with meshoptimizer's codec, and the length of the fallback buffer
    without data its views point into; the normals octahedral-filtered into 4 bytes (normalized int8, with the quantization
    extension)."""
    from meshoptimizer._loader import lib
    import meshoptimizer
    normal = np.zeros(len(normals) * 4, np.int8)
    lib.meshopt_encodeFilterOct(normal.ctypes.data_as(ctypes.c_void_p), ctypes.c_size_t(len(normals)),
                                ctypes.c_size_t(4), ctypes.c_int(8),
                                np.ascontiguousarray(np.c_[normals, np.zeros(len(normals))], np.float32)
                                .ctypes.data_as(ctypes.c_void_p))
    streams = [("POSITION", positions, "VEC3", _FLOAT, 12, {}), ("NORMAL", normal.reshape(-1, 4), "VEC3", _BYTE, 4,
                                                                 {"normalized": True}),
               ("TEXCOORD_0", texcoords, "VEC2", _FLOAT, 8, {})]
    fallback, attributes = 0, {}
    for name, data, kind, component, stride, fields in streams:
        encoded = meshoptimizer.encode_vertex_buffer(np.ascontiguousarray(data), len(data), stride)
        view = _meshopt_view(b, encoded, fallback, len(data), stride, "ATTRIBUTES",
                             "OCTAHEDRAL" if name == "NORMAL" else "NONE", byteStride=stride, target=34962)
        bounds = _bounds(positions) if name == "POSITION" else {}
        attributes[name] = b.accessor(data, kind, component, view=view, count=len(data), **fields, **bounds)
        fallback += len(data) * stride
    encoded = meshoptimizer.encode_index_buffer(indices, len(indices), len(positions))
    view = _meshopt_view(b, encoded, fallback, len(indices), 4, "TRIANGLES", "NONE", target=34963)
    primitive = {"attributes": attributes, "indices": b.accessor(indices, "SCALAR", _UINT, view=view)}
    return primitive, fallback + 4 * len(indices)


def _meshopt_view(b: Builder, encoded: bytes, fallback_offset: int, count: int, stride: int, mode: str, kind: str,
                  **fields) -> int:
    compressed = b.view(encoded)
    source = b.views.pop(compressed)
    extension = {"buffer": 0, "byteOffset": source["byteOffset"], "byteLength": source["byteLength"],
                 "byteStride": stride, "count": count, "mode": mode}
    if kind != "NONE":
        extension["filter"] = kind
    b.views.append({"buffer": 1, "byteOffset": fallback_offset, "byteLength": count * stride, **fields,
                    "extensions": {"EXT_meshopt_compression": extension}})
    return len(b.views) - 1
