"""EXT_texture_webp: a texture's image as WebP (decoded by Pillow), with
the texture's own source as the fallback for viewers without it. Where
this Pillow cannot decode WebP the fallback is used, and said once; a
texture with no fallback is then refused by the reader. Written back, a
WebP texture keeps its bytes in the extension and gets a PNG fallback as
its core source."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def webp_decodes() -> bool:
    """Whether this Pillow was built with WebP."""
    from PIL import features
    return bool(features.check("webp"))


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """The texture's source: the WebP image where Pillow decodes it, else the fallback it has."""
    source = reader.doc.index(value, "source", pointer, "images")
    if webp_decodes():
        fields["source"] = source
    else:
        reader.warn_once("webp", pointer, "this Pillow cannot decode WebP: textures use their fallback images "
                         "(pip install --upgrade pillow)")


def write(writer, texture) -> dict | None:
    """A WebP texture's own bytes as the extension's source (the core source is its PNG fallback)."""
    if texture.mime_type != "image/webp" or texture.encoded is None:
        return None
    return {"source": writer.encoded_image(id(texture), texture.encoded, "image/webp")}


EXTENSION = register_extension(GltfExtension("EXT_texture_webp", "texture", read, write,
                                             doc="WebP images", image_types=("image/webp",)))
