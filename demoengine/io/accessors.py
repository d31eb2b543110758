"""Buffers, buffer views and accessors: resolving a buffer's bytes (GLB chunk,
data URI or file beside the asset), then decoding accessors with NumPy,
strides, matrix column padding and sparse substitution included. Every size
is checked against the file and the allocation limit before any array is
made. The writing side packs arrays back into one buffer."""

from __future__ import annotations

import base64
import binascii
import os
import re
import stat
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

from ..errors import ConfigError
from ..normalized import to_fractions
from .budget import Budget
from .gltf_extensions import ext_meshopt_compression as meshopt
from .document import Document
from .options import LoadOptions

COMPONENT_TYPES = {5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
                   5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4")}
COMPONENT_OF_DTYPE = {v.newbyteorder("="): k for k, v in COMPONENT_TYPES.items()}
TYPE_SHAPES = {"SCALAR": (1,), "VEC2": (2,), "VEC3": (3,), "VEC4": (4,), "MAT2": (2, 2), "MAT3": (3, 3),
               "MAT4": (4, 4)}
SHAPE_TYPES = {(1,): "SCALAR", (2,): "VEC2", (3,): "VEC3", (4,): "VEC4", (2, 2): "MAT2", (3, 3): "MAT3",
               (4, 4): "MAT4"}
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
VIEW_TARGETS = (ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER)
#: The MIME types glTF allows for a buffer's data URI.
BUFFER_TYPES = ("application/octet-stream", "application/gltf-buffer")
_DATA_URI = re.compile(r"^data:([^;,]*)(;base64)?,(.*)$", re.S)
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
_WINDOWS_DRIVE = re.compile(r"^[A-Za-z]:[\\/]")


def _align4(n: int) -> int:
    return (n + 3) & ~3


def element_layout(component: np.dtype, shape: tuple[int, ...]) -> tuple[int, int]:
    """(bytes per element, bytes per matrix column): columns of 1- and 2-byte
    matrices are padded to 4 bytes, as glTF lays them out."""
    if len(shape) == 2:
        column = _align4(shape[0] * component.itemsize)
        return column * shape[1], column
    return shape[0] * component.itemsize, 0


def resolve_uri(doc: Document, uri: str, pointer: str, base: Path | None, options: LoadOptions,
                size_limit: int) -> tuple[bytes, str | None]:
    """The bytes a URI names and the MIME type of a data URI: data URIs are
    decoded; relative paths are read next to the asset, and may not leave
    its folder unless the options allow."""
    match = _DATA_URI.match(uri)
    if match:
        mime, is_base64, payload = match.groups()
        if len(payload) * 3 // 4 > size_limit:
            raise doc.error(pointer, f"the data URI holds more than {size_limit} bytes")
        try:
            data = base64.b64decode(payload, validate=True) if is_base64 else unquote(payload).encode("latin-1")
        except (binascii.Error, ValueError, UnicodeEncodeError):
            raise doc.error(pointer, "the data URI is not valid base64") from None
        return data, mime or None
    if uri[:5].lower() == "data:":
        raise doc.error(pointer, "the data URI is malformed", hint="write it as data:<MIME type>;base64,<data>")
    if base is None:
        raise doc.error(pointer, "an external URI in an asset read from memory",
                        hint="embed the data, or load the asset from its file")
    text = unquote(uri)
    if "\x00" in text:
        raise doc.error(pointer, f"URI {uri!r} holds a NUL character, which no file name can",
                        hint="write the file's name as it is, percent-encoding what needs it")
    drive = _WINDOWS_DRIVE.match(text)
    if _SCHEME.match(text) and not drive:
        if not text.lower().startswith("file:"):
            raise doc.error(pointer, f"URI scheme of {uri!r} is not supported",
                            hint="use relative file paths or data URIs")
        path, outside = Path(urlparse(text).path), True
    else:
        path = Path(text)
        outside = path.is_absolute() or bool(drive) or ".." in re.split(r"[\\/]", text)
    path = path if path.is_absolute() else base / path
    if not options.allow_outside and (outside or not _inside(path, base)):
        through = "" if outside else " through a link"
        raise doc.error(pointer, f"URI {uri!r} leaves the asset's folder{through}",
                        hint="pass LoadOptions(allow_outside=True) if you trust this file")
    try:
        status = path.stat()  # follows links: what would be read
        if not stat.S_ISREG(status.st_mode):
            raise doc.error(pointer, f"{path} is not a regular file (a device, pipe, socket or folder)",
                            hint="the file should be the data itself, beside the asset")
        if status.st_size > size_limit:
            raise doc.error(pointer, f"{path} has {status.st_size} bytes, more than the limit of {size_limit}")
        return path.read_bytes(), None
    except OSError as exc:
        raise doc.error(pointer, f"cannot read {path} ({exc.strerror or exc})",
                        hint="the file should sit beside the asset") from None


def _inside(path: Path, folder: Path) -> bool:
    """Whether ``path``, its links followed, lies within ``folder`` (links followed too)."""
    real, root = os.path.realpath(path), os.path.realpath(folder)
    return os.path.commonpath([real, root]) == root


class Buffers:
    """The asset's buffers and views, read on first use, and its accessors."""

    def __init__(self, doc: Document, base: Path | None, binary: memoryview | None, options: LoadOptions,
                 budget: Budget, warn_once=None):
        self.doc = doc
        self.warn_once = warn_once or (lambda topic, pointer, what: None)
        self.base = base
        self.binary = binary
        self.options = options
        self.budget = budget
        self._buffers: dict[int, memoryview] = {}
        self._views: dict[int, tuple[memoryview, int | None]] = {}
        self._accessors: dict[tuple[int, bool], np.ndarray] = {}

    def buffer(self, index: int) -> memoryview:
        """A buffer's bytes, exactly byteLength long, charged to the budget when first read."""
        if index in self._buffers:
            return self._buffers[index]
        doc, pointer = self.doc, f"/buffers/{index}"
        buffer = doc.array("buffers")[index]
        length = doc.integer(buffer, "byteLength", pointer, minimum=1)
        uri = doc.get(buffer, "uri", pointer, str, None)
        if uri is None and meshopt.fallback_buffer(buffer):
            if meshopt.codec() is None:
                raise doc.error(pointer, "the buffer holds no data: its views are compressed with meshoptimizer's "
                                "codec, which is not installed", hint="pip install 'demoengine[compression]'")
            self._buffers[index] = memoryview(b"")  # a placeholder: its views are decoded from elsewhere
            return self._buffers[index]
        if uri is None:
            if index != 0 or self.binary is None:
                raise doc.error(pointer, "a buffer without a URI needs the GLB's BIN chunk (only buffer 0)")
            data = self.binary  # part of the file, already charged
        else:
            self.budget.charge(length, f"{pointer}/byteLength", f"buffer {index}")
            data, mime = resolve_uri(doc, uri, f"{pointer}/uri", self.base, self.options, self.budget.left + length)
            self.budget.charge(max(0, len(data) - length), f"{pointer}/uri", f"the rest of buffer {index}'s data")
            if mime is not None and mime not in BUFFER_TYPES:
                raise doc.error(f"{pointer}/uri", f"a buffer's data URI has the MIME type {mime!r}",
                                hint="use " + " or ".join(BUFFER_TYPES))
        if len(data) < length:
            raise doc.error(f"{pointer}/byteLength", f"says {length} bytes but the data has {len(data)}")
        self._buffers[index] = memoryview(data)[:length]
        return self._buffers[index]

    def view(self, index: int) -> tuple[memoryview, int | None]:
        """A buffer view's bytes and byte stride (None when tightly packed), decoded once where the view is
        compressed (EXT_meshopt_compression)."""
        if index not in self._views:
            self._views[index] = self._view(index)
        return self._views[index]

    def _view(self, index: int) -> tuple[memoryview, int | None]:
        doc, pointer = self.doc, f"/bufferViews/{index}"
        view = doc.array("bufferViews")[index]
        buffer = doc.index(view, "buffer", pointer, "buffers")
        offset = doc.integer(view, "byteOffset", pointer, 0)
        length = doc.integer(view, "byteLength", pointer, minimum=1)
        stride = doc.integer(view, "byteStride", pointer, None, minimum=4, maximum=252)
        target = doc.get(view, "target", pointer, int, None)
        if target is not None and target not in VIEW_TARGETS:
            raise doc.error(f"{pointer}/target", f"{target} is not ARRAY_BUFFER (34962) or ELEMENT_ARRAY_BUFFER "
                            "(34963)")
        if stride is not None:
            if stride % 4:
                raise doc.error(f"{pointer}/byteStride", f"{stride} is not a multiple of 4")
            if stride > length:
                raise doc.error(f"{pointer}/byteStride", f"a stride of {stride} is longer than the view's "
                                f"{length} bytes")
            if target == ELEMENT_ARRAY_BUFFER:
                raise doc.error(f"{pointer}/byteStride", "a view of indices (target 34963) has no byte stride")
        extensions = view.get("extensions")
        if isinstance(extensions, dict) and meshopt.NAME in extensions:
            decoded = meshopt.decoded_view(self, view, pointer)
            if decoded is not None:
                if len(decoded) < length:
                    raise doc.error(f"{pointer}/byteLength", f"says {length} bytes but the decoded data has "
                                    f"{len(decoded)}")
                return decoded[:length], stride
        data = self.buffer(buffer)
        if offset + length > len(data):
            raise doc.error(pointer, f"bytes {offset}..{offset + length} run past buffer {buffer} "
                            f"({len(data)} bytes)")
        return data[offset:offset + length], stride

    def view_target(self, index: int) -> int | None:
        """What a buffer view says it holds: ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER or None."""
        view = self.doc.array("bufferViews")[index]
        target = view.get("target")
        return target if target in VIEW_TARGETS else None

    def accessor(self, index: int, *, normalize: bool = False) -> np.ndarray:
        """Accessor ``index`` as an array: (count,) for SCALAR, (count, n) for
        vectors, (count, n, n) matrices in the engine's row-major use (glTF
        stores columns). ``normalize`` turns normalized integers into floats."""
        normalize = normalize and self.doc.array("accessors")[index].get("normalized") is True
        key = (index, normalize)  # float and plain integer accessors are decoded once for both uses
        if key not in self._accessors:
            self._accessors[key] = self._decode(index, normalize)
        return self._accessors[key]

    def _decode(self, index: int, normalize: bool) -> np.ndarray:
        doc, pointer = self.doc, f"/accessors/{index}"
        accessor = doc.array("accessors")[index]
        component_type = doc.get(accessor, "componentType", pointer, int)
        if component_type not in COMPONENT_TYPES:
            raise doc.error(f"{pointer}/componentType", f"{component_type} is not a glTF component type")
        component = COMPONENT_TYPES[component_type]
        kind = doc.get(accessor, "type", pointer, str)
        if kind not in TYPE_SHAPES:
            raise doc.error(f"{pointer}/type", f"{kind!r} is not one of {sorted(TYPE_SHAPES)}")
        shape = TYPE_SHAPES[kind]
        count = doc.integer(accessor, "count", pointer, minimum=1)
        normalized = doc.get(accessor, "normalized", pointer, bool, False)
        if normalized and component_type in (5125, 5126):
            raise doc.error(f"{pointer}/normalized", "only 8- and 16-bit integers can be normalized")
        element, column = element_layout(component, shape)
        decoded = count * int(np.prod(shape)) * component.itemsize
        fractions = decoded * 4 // component.itemsize if normalize and normalized else 0  # a float32 copy
        transposed = (fractions or decoded) if len(shape) == 2 else 0  # matrices turned row-major: a copy
        self.budget.charge(decoded + fractions + transposed, f"{pointer}/count", f"accessor {index} ({count} x {kind})")
        offset = doc.integer(accessor, "byteOffset", pointer, 0)
        if offset % component.itemsize:
            raise doc.error(f"{pointer}/byteOffset", f"{offset} is not a multiple of the component size")
        view_index = doc.index(accessor, "bufferView", pointer, "bufferViews", None)
        if view_index is None:
            if offset:
                raise doc.error(f"{pointer}/byteOffset", "an accessor without a buffer view has no offset")
            flat = np.zeros((count,) + shape, dtype=component.newbyteorder("="))
        else:
            flat = self._strided(view_index, offset, count, component, shape, element, column, pointer)
        if "sparse" in accessor:
            self._apply_sparse(accessor["sparse"], f"{pointer}/sparse", flat, count, component, shape)
        # A float64 sum of float32 values is finite exactly when every value is (it cannot overflow), and
        # needs no temporary array: only a file with bad values pays for finding them.
        if component.kind == "f" and not np.isfinite(flat.sum(dtype=np.float64)):
            finite = np.isfinite(flat.reshape(count, -1)).all(axis=1)
            raise doc.error(pointer, f"element {int(np.argmin(finite))} (and {int(count - finite.sum()) - 1} more) is "
                            "NaN or infinite", hint="the exporter wrote invalid numbers; fix or re-export the model")
        if normalize and normalized:
            flat = to_fractions(flat)
        if len(shape) == 2:
            flat = np.ascontiguousarray(flat.transpose(0, 2, 1))  # glTF stores matrices by column
        return flat[:, 0] if shape == (1,) else flat

    def _strided(self, view_index, offset, count, component, shape, element, column, pointer) -> np.ndarray:
        doc = self.doc
        data, stride = self.view(view_index)
        stride = stride or element
        if stride < element:
            raise doc.error(f"/bufferViews/{view_index}/byteStride",
                            f"stride {stride} is less than the {element}-byte elements of {pointer}")
        needed = offset + stride * (count - 1) + element
        if needed > len(data):
            raise doc.error(pointer, f"needs {needed} bytes but buffer view {view_index} has {len(data)}",
                            hint="the accessor runs past its buffer view")
        if len(shape) == 2:
            columns, rows = shape
            strides = (stride, column, component.itemsize)
            layout = (count, columns, rows)
        else:
            strides = (stride, component.itemsize)
            layout = (count, shape[0])
        array = np.ndarray(layout, dtype=component, buffer=data, offset=offset, strides=strides)
        return np.array(array, dtype=component.newbyteorder("="))  # a contiguous copy in native order

    def _apply_sparse(self, sparse, pointer, dense, count, component, shape) -> None:
        doc = self.doc
        if not isinstance(sparse, dict):
            raise doc.error(pointer, "must be an object")
        n = doc.integer(sparse, "count", pointer, minimum=1, maximum=count)
        indices_info = doc.get(sparse, "indices", pointer, dict)
        values_info = doc.get(sparse, "values", pointer, dict)
        index_type = doc.get(indices_info, "componentType", f"{pointer}/indices", int)
        if index_type not in (5121, 5123, 5125):
            raise doc.error(f"{pointer}/indices/componentType", f"{index_type} is not an unsigned integer type")
        index_dtype = COMPONENT_TYPES[index_type]
        indices = self._packed(indices_info, f"{pointer}/indices", n, index_dtype, (1,))[:, 0].astype(np.int64)
        if np.any(indices >= count) or np.any(np.diff(indices) <= 0):
            raise doc.error(f"{pointer}/indices", f"sparse indices must increase strictly and stay below {count}")
        element_shape = (shape[1], shape[0]) if len(shape) == 2 else shape
        values = self._packed(values_info, f"{pointer}/values", n, component, element_shape)
        dense[indices] = values.reshape((n,) + dense.shape[1:])

    def _packed(self, info, pointer, count, dtype, shape) -> np.ndarray:
        doc = self.doc
        view_index = doc.index(info, "bufferView", pointer, "bufferViews")
        offset = doc.integer(info, "byteOffset", pointer, 0)
        data, _ = self.view(view_index)
        size = count * int(np.prod(shape)) * dtype.itemsize
        if offset + size > len(data):
            raise doc.error(pointer, f"needs {offset + size} bytes but buffer view {view_index} has {len(data)}")
        self.budget.charge(size * (1 + 8 // dtype.itemsize), pointer, "a sparse accessor's indices or values")
        array = np.frombuffer(data, dtype=dtype, count=count * int(np.prod(shape)), offset=offset)
        return array.astype(dtype.newbyteorder("=")).reshape((count,) + shape)


def _storable(array: np.ndarray) -> np.ndarray:
    """``array`` in a component type glTF has: float64 as float32, other integers as uint32 or float32."""
    data = np.asarray(array)
    if data.dtype == np.float64:
        return data.astype(np.float32)
    if data.dtype.kind in "iu" and data.dtype.newbyteorder("=") not in COMPONENT_OF_DTYPE:
        return data.astype(np.uint32 if data.min(initial=0) >= 0 else np.float32)
    return data


class BufferWriter:
    """Packs arrays into one buffer, each in a view of its own (4-byte
    aligned), and makes the accessors; an array written twice (the same
    object) is one accessor."""

    def __init__(self):
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []
        #: Bytes of the data-less buffer (index 1) that meshopt-compressed views point into.
        self.fallback_size = 0
        self._written: dict[tuple, int] = {}
        self._keep: list[np.ndarray] = []

    def add(self, array: np.ndarray, *, target: int | None = None, bounds: bool = False,
            normalized: bool = False, matrices: bool = False, meshopt: str | None = None,
            vertex_count: int = 0) -> int:
        """Write ``array`` ((count,), (count, n), or (count, n, n) matrices in the
        engine's row-major use) and return its accessor index. ``meshopt``
        (``"ATTRIBUTES"``, ``"TRIANGLES"``, ``"INDICES"``) writes it compressed by
        meshoptimizer's codec (EXT_meshopt_compression; indices of ``vertex_count``
        vertices)."""
        key = (id(array), matrices, meshopt)
        if key in self._written:
            return self._written[key]
        data = _storable(array)
        shape = (1,) if data.ndim == 1 else tuple(data.shape[1:])
        if matrices:
            data = data.transpose(0, 2, 1)
        component = data.dtype.newbyteorder("=")
        packed = np.ascontiguousarray(data, dtype=component.newbyteorder("<"))
        if len(shape) == 2 and component.itemsize < 4:
            raise ConfigError("matrices of 8- and 16-bit components are not written",
                              hint="give float32 matrices (glTF would need each column padded to 4 bytes)")
        if meshopt is not None and meshopt != "ATTRIBUTES" and component.itemsize == 1:
            packed = packed.astype("<u2")  # the codec's indices are 2 or 4 bytes
        element = int(np.prod(shape)) * packed.dtype.itemsize
        stride = None
        if (target == 34962 or meshopt == "ATTRIBUTES") and element % 4:
            # glTF aligns every vertex attribute element to 4 bytes (and meshopt's codec its strides): pad each
            stride = _align4(element)
            padded = np.zeros((len(packed), stride), dtype=np.uint8)
            padded[:, :element] = packed.reshape(len(packed), -1).view(np.uint8).reshape(len(packed), element)
            payload = padded.tobytes()
            if meshopt is None:  # the last element's padding is not needed (the codec encodes whole strides)
                payload = payload[:stride * (len(packed) - 1) + element]
        else:
            payload = packed.tobytes()
        if meshopt is not None:
            view = self._compressed_view(payload, len(packed), stride or element, meshopt, vertex_count)
        else:
            view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(payload)}
            self._append(payload)
        if stride is not None:
            view["byteStride"] = stride
        if target is not None:
            view["target"] = target
        self.views.append(view)
        self._written[key] = self._accessor(packed if meshopt else data, {"bufferView": len(self.views) - 1}, bounds,
                                            normalized)
        self._keep.append(array)  # ids stay unique while the writer lives
        return self._written[key]

    def _append(self, payload: bytes) -> None:
        self.chunks.append(payload + b"\0" * (_align4(len(payload)) - len(payload)))
        self.size += _align4(len(payload))

    def _compressed_view(self, payload: bytes, count: int, stride: int, mode: str, vertex_count: int) -> dict:
        """A view into the fallback buffer whose bytes are held, encoded, in the file's buffer."""
        from .gltf_extensions.ext_meshopt_compression import NAME, encoded_view  # it imports this module
        encoded = encoded_view(payload, count, stride, mode, vertex_count)
        extension = {"buffer": 0, "byteOffset": self.size, "byteLength": len(encoded), "byteStride": stride,
                     "count": count, "mode": mode}
        self._append(encoded)
        view = {"buffer": 1, "byteOffset": self.fallback_size, "byteLength": count * stride,
                "extensions": {NAME: extension}}
        self.fallback_size += _align4(count * stride)
        return view

    def describe(self, array: np.ndarray, *, bounds: bool = False) -> int:
        """An accessor for ``array`` whose data lies elsewhere (an extension's compressed stream): its
        type, count and bounds, without a buffer view."""
        return self._accessor(_storable(array), {}, bounds, False)

    def _accessor(self, data: np.ndarray, accessor: dict, bounds: bool, normalized: bool) -> int:
        component = data.dtype.newbyteorder("=")
        shape = (1,) if data.ndim == 1 else tuple(data.shape[1:])
        accessor.update(componentType=COMPONENT_OF_DTYPE[component], count=int(len(data)), type=SHAPE_TYPES[shape])
        if normalized:
            accessor["normalized"] = True
        if bounds:
            flat = data.reshape(len(data), -1)
            accessor["min"] = [float(v) if component.kind == "f" else int(v) for v in flat.min(axis=0)]
            accessor["max"] = [float(v) if component.kind == "f" else int(v) for v in flat.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def add_bytes(self, payload: bytes) -> int:
        """Write raw bytes (an image) in a view of their own; return the view index."""
        self.views.append({"buffer": 0, "byteOffset": self.size, "byteLength": len(payload)})
        self._append(payload)
        return len(self.views) - 1

    def blob(self) -> bytes:
        """The whole buffer."""
        return b"".join(self.chunks)
