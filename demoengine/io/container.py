"""Reading a glTF container: the GLB header and chunks, or a .gltf's JSON,
checked before anything is allocated, with errors that say what is wrong
and where (byte offsets in the GLB, line and column in the JSON)."""

from __future__ import annotations

import json
import stat
import struct
from dataclasses import dataclass
from pathlib import Path

from ..errors import AssetError
from .budget import Budget
from .document import Document
from .extensions import warn
from .options import LoadOptions

GLB_MAGIC = 0x46546C67  # b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942


class _NotJSON(ValueError):
    """NaN or Infinity, which Python's parser accepts and JSON does not."""


def _refuse_constant(name: str):
    raise _NotJSON(name)


def parse_json(text: bytes | str, where: str) -> dict:
    """The document's JSON object; syntax errors name the line and column."""
    try:
        if isinstance(text, (bytes, memoryview)):
            text = bytes(text).decode("utf-8")
        document = json.loads(text, parse_constant=_refuse_constant)
    except UnicodeDecodeError as exc:
        raise AssetError(f"the JSON is not UTF-8 (byte {exc.start})", where=where) from None
    except _NotJSON as exc:
        raise AssetError(f"the JSON holds {exc}, which is not a JSON number", where=where,
                         hint="the exporter wrote invalid numbers") from None
    except json.JSONDecodeError as exc:
        raise AssetError(f"invalid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}", where=where,
                         hint="the file is damaged or not glTF") from None
    except RecursionError:
        raise AssetError("the JSON nests too deeply", where=where) from None
    if not isinstance(document, dict):
        raise AssetError("the JSON document is not an object", where=f"{where} /")
    return document


def split_glb(data: bytes, where: str) -> tuple[dict, memoryview | None]:
    """Validate a GLB and return its JSON object and BIN chunk (None if absent;
    a view into ``data``, not a copy). Bytes after the length the header
    gives (padding some tools add) are ignored with a warning."""
    if len(data) < 12:
        raise AssetError(f"a GLB needs a 12-byte header, the file has {len(data)} bytes", where=where)
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != GLB_MAGIC:
        raise AssetError(f"wrong GLB magic {bytes(data[:4])!r} (expected b'glTF')", where=where,
                         hint="is this a .gltf JSON file with a .glb name?")
    if version != 2:
        raise AssetError(f"GLB version {version} is not supported (only 2)", where=where)
    if length > len(data):
        raise AssetError(f"the GLB header says {length} bytes but the file has {len(data)}", where=where,
                         hint="the file is truncated")
    if length < len(data):
        warn(f"{where}: {len(data) - length} bytes after the GLB's declared length of {length} are ignored")
    offset, chunks, view = 12, [], memoryview(data)
    while offset < length:
        if offset + 8 > length:
            raise AssetError(f"truncated chunk header at byte {offset}", where=where)
        size, kind = struct.unpack_from("<II", data, offset)
        if size % 4:
            raise AssetError(f"chunk at byte {offset} is {size} bytes, not a multiple of 4", where=where)
        if offset + 8 + size > length:
            raise AssetError(f"chunk at byte {offset} claims {size} bytes, past the end of the file", where=where)
        chunks.append((kind, view[offset + 8:offset + 8 + size], offset))
        offset += 8 + size
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise AssetError("the first GLB chunk must be JSON", where=where)
    document = parse_json(bytes(chunks[0][1]).rstrip(b" \x00"), f"{where} (JSON chunk)")
    binary = None
    for number, (kind, payload, at) in enumerate(chunks[1:], start=1):
        if kind == CHUNK_BIN:
            if number != 1:
                raise AssetError(f"the BIN chunk at byte {at} is chunk {number}; it must follow the JSON chunk",
                                 where=where)
            binary = payload
        elif kind == CHUNK_JSON:
            raise AssetError(f"a second JSON chunk at byte {at}", where=where)
    return document, binary


@dataclass
class Opened:
    """A file's container taken apart: its document, the folder its URIs are
    relative to, the GLB's BIN chunk, and the byte budget already charged
    for the file itself."""

    doc: Document
    base: Path | None
    binary: memoryview | None
    budget: Budget


def open_container(source: str | Path | bytes, options: LoadOptions) -> Opened:
    """Read a .gltf or .glb file (a path, or the bytes of one) as far as its JSON."""
    if isinstance(source, (bytes, bytearray)):
        data, where, base = bytes(source), "<bytes>", None
    else:
        path = Path(source)
        where, base = str(path), path.parent
        try:
            status = path.stat()
            if not stat.S_ISREG(status.st_mode):
                raise AssetError("cannot read the file (it is a folder, device, pipe or socket)", where=where)
            size = status.st_size
            if size > options.max_bytes:
                raise AssetError(f"the file has {size} bytes, more than the limit of {options.max_bytes}",
                                 where=where, hint="raise LoadOptions.max_bytes if the file is genuine")
            data = path.read_bytes()
        except OSError as exc:
            raise AssetError(f"cannot read the file ({exc.strerror or exc})", where=where) from None
    if data[:4] == GLB_MAGIC.to_bytes(4, "little") or (not isinstance(source, (bytes, bytearray))
                                                        and str(source).lower().endswith(".glb")):
        document, binary = split_glb(data, where)
    else:
        document, binary = parse_json(data, where), None
    doc = Document(document, where)
    budget = Budget(doc, options.max_bytes)
    budget.charge(len(data), "", "the file")
    return Opened(doc, base, binary, budget)
