"""DEMOENGINE_texture: a texture other than a plain 2D image (a cube map,
a 2D array, a 3D texture), as layers stacked down its image
(docs/scene-format.md)."""

from __future__ import annotations

from ...params import TEXTURE_KINDS
from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A texture's ``kind`` and ``layers`` (a cube's default six)."""
    doc = reader.doc
    kind = doc.get(value, "kind", pointer, str)
    if kind not in TEXTURE_KINDS:
        raise doc.error(f"{pointer}/kind", f"{kind!r} is not one of {tuple(TEXTURE_KINDS)}")
    fields["kind"] = kind
    fields["layers"] = doc.integer(value, "layers", pointer, 6 if kind == "cube" else 1, minimum=1,
                                   maximum=reader.options.max_bytes)


def write(writer, texture) -> dict | None:
    """The kind and layers of a texture that is not 2D."""
    return None if texture.kind == "2d" else {"kind": texture.kind, "layers": texture.layers}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_texture", "texture", read, write,
                                             doc="cube maps, arrays and 3D textures"))
