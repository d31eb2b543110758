"""EXT_meshopt_compression: buffer views whose bytes are meshoptimizer's
vertex or index codec output, decoded by the meshoptimizer library (the
``compression`` extra) into the view the accessors then read as usual,
with the codec's filters (octahedral normals, quaternions, exponent
floats) undone. A view keeps its uncompressed fallback bytes where the
file has them: those are read, and the missing decoder said once, when
meshoptimizer is not installed.

meshoptimizer's Python wrapper (0.2.30a0) sizes its raw-mode vertex
output by element rather than by byte and writes 2-byte indices into a
4-byte array, so the decoder's C functions are called here, through the
wrapper's own ctypes library, with outputs sized as the codec needs.

Written back (a primitive whose ``compression`` is ``"meshopt"``), each of
its views is encoded by the wrapper's encoders (which size their outputs
right) into the file's buffer, the views pointing into a fallback buffer
without data, the extension required.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .registry import GltfExtension, register_extension

NAME = "EXT_meshopt_compression"
MODES = ("ATTRIBUTES", "TRIANGLES", "INDICES")
FILTERS = {"NONE": None, "OCTAHEDRAL": "meshopt_decodeFilterOct", "QUATERNION": "meshopt_decodeFilterQuat",
           "EXPONENTIAL": "meshopt_decodeFilterExp"}
_DECODERS = {"ATTRIBUTES": "meshopt_decodeVertexBuffer", "TRIANGLES": "meshopt_decodeIndexBuffer",
             "INDICES": "meshopt_decodeIndexSequence"}


def codec():
    """meshoptimizer's C library, or None where the package is not installed."""
    try:
        from meshoptimizer._loader import lib
    except ImportError:
        return None
    return lib


def encoded_view(payload: bytes, count: int, stride: int, mode: str, vertex_count: int) -> bytes:
    """meshoptimizer's codec output for ``count`` elements of ``stride`` bytes of ``mode`` data (indices of
    ``vertex_count`` vertices)."""
    import meshoptimizer
    if mode == "ATTRIBUTES":
        return bytes(meshoptimizer.encode_vertex_buffer(np.frombuffer(payload, np.uint8).reshape(count, stride),
                                                        count, stride))
    indices = np.frombuffer(payload, np.uint16 if stride == 2 else np.uint32, count)
    encode = meshoptimizer.encode_index_buffer if mode == "TRIANGLES" else meshoptimizer.encode_index_sequence
    return bytes(encode(indices, count, vertex_count))


def decoded_view(buffers, view: dict, pointer: str) -> memoryview | None:
    """The bytes of buffer view ``view`` (at ``pointer``) decoded from its compressed source, or None where
    meshoptimizer is missing and the view's own fallback bytes are to be read instead."""
    doc = buffers.doc
    ext_pointer = f"{pointer}/extensions/{NAME}"
    value = doc.get(doc.get(view, "extensions", pointer, dict), NAME, f"{pointer}/extensions", dict)
    lib = codec()
    if lib is None:
        if NAME in doc.get(doc.json, "extensionsRequired", "", list, []) or _fallback_only(buffers, view, pointer):
            raise doc.error(ext_pointer, "the view is compressed with meshoptimizer's codec, and meshoptimizer "
                            "is not installed", hint="pip install 'demoengine[compression]'")
        buffers.warn_once(NAME, ext_pointer, "meshoptimizer is not installed: compressed buffer views use their "
                          "fallback data (pip install 'demoengine[compression]')")
        return None
    count = doc.integer(value, "count", ext_pointer, minimum=1)
    stride = doc.integer(value, "byteStride", ext_pointer, minimum=1, maximum=256)
    mode = doc.get(value, "mode", ext_pointer, str)
    kind = doc.get(value, "filter", ext_pointer, str, "NONE")
    if mode not in MODES:
        raise doc.error(f"{ext_pointer}/mode", f"{mode!r} is not one of {MODES}")
    if kind not in FILTERS or (kind != "NONE" and mode != "ATTRIBUTES"):
        raise doc.error(f"{ext_pointer}/filter", f"{kind!r} is not a filter of {mode} data",
                        hint=f"the filters of ATTRIBUTES are {', '.join(FILTERS)}; index data has none")
    if mode == "ATTRIBUTES" and stride % 4 or mode != "ATTRIBUTES" and stride not in (2, 4):
        raise doc.error(f"{ext_pointer}/byteStride", f"a stride of {stride} for {mode} data",
                        hint="vertex data strides are multiples of 4 up to 256; indices are 2 or 4 bytes")
    source = buffers.buffer(doc.index(value, "buffer", ext_pointer, "buffers"))
    offset = doc.integer(value, "byteOffset", ext_pointer, 0)
    length = doc.integer(value, "byteLength", ext_pointer, minimum=1)
    if offset + length > len(source):
        raise doc.error(ext_pointer, f"bytes {offset}..{offset + length} run past its buffer ({len(source)} bytes)")
    buffers.budget.charge(count * stride, f"{ext_pointer}/count", f"{count} decoded elements of {stride} bytes")
    encoded = np.frombuffer(source, np.uint8, length, offset)
    output = np.empty(count * stride, np.uint8)
    status = getattr(lib, _DECODERS[mode])(output.ctypes.data_as(ctypes.c_void_p), ctypes.c_size_t(count),
                                           ctypes.c_size_t(stride), encoded.ctypes.data_as(ctypes.POINTER(
                                               ctypes.c_ubyte)), ctypes.c_size_t(length))
    if status != 0:
        raise doc.error(ext_pointer, f"meshoptimizer cannot decode the data (error {status}): it is corrupt or "
                        "not this codec's", hint="re-export the file (gltfpack, glTF-Transform)")
    if FILTERS[kind] is not None:
        if kind in ("OCTAHEDRAL", "QUATERNION") and stride not in (4, 8) or kind == "EXPONENTIAL" and stride % 4:
            raise doc.error(f"{ext_pointer}/byteStride", f"a stride of {stride} for the {kind} filter",
                            hint="octahedral and quaternion data are 4 or 8 bytes; exponent data multiples of 4")
        getattr(lib, FILTERS[kind])(output.ctypes.data_as(ctypes.c_void_p), ctypes.c_size_t(count),
                                    ctypes.c_size_t(stride))
    return memoryview(output)


def _fallback_only(buffers, view: dict, pointer: str) -> bool:
    """Whether the view's own buffer is a placeholder without data."""
    doc = buffers.doc
    buffer = doc.array("buffers")[doc.index(view, "buffer", pointer, "buffers")]
    return fallback_buffer(buffer) and "uri" not in buffer


def fallback_buffer(buffer: dict) -> bool:
    """Whether a buffer is marked as the extension's ``fallback``: the compressed views' placeholder."""
    extensions = buffer.get("extensions")
    marker = extensions.get(NAME) if isinstance(extensions, dict) else None
    return isinstance(marker, dict) and marker.get("fallback") is True


EXTENSION = register_extension(GltfExtension(
    NAME, "bufferView", handled_by="io/accessors.py (Buffers.view), decoding with this module",
    doc="meshoptimizer-compressed vertex and index data"))
