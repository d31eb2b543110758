"""The registry of glTF extensions (three.js's GLTFLoader plug-ins): each
is one :class:`GltfExtension`, naming the kind of glTF object it sits on,
with a read side (what its JSON puts into the scene object being made)
and a write side (its JSON for a scene object, or None where the object
needs none). The reader and writer call every registered extension of an
object's kind, so a new extension is one module that registers itself.

Some extensions are the reader's and writer's own structure rather than
a property of one object (lights in the root, animation pointers, a
scene's timeline, surfaces other than glTF's material): they are
registered without read and write sides, so that files that use or
require them are accepted, and the module that handles them is named.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ...errors import ConfigError

#: The kinds of glTF object an extension may sit on.
OBJECT_KINDS = ("root", "scene", "node", "mesh", "primitive", "material", "textureInfo", "texture", "camera",
                "light", "skin", "animation", "buffer", "bufferView")


@dataclass(frozen=True)
class GltfExtension:
    """One extension. ``read(reader, value, pointer, fields)`` puts what the extension's JSON ``value``
    (at ``pointer``) holds into ``fields``, the keyword arguments of the scene object being made (the
    reader's :class:`~demoengine.io.document.Document` is ``reader.doc``); ``write(writer, obj)`` gives
    its JSON for scene object ``obj``, or None. ``kept``: the reader leaves its JSON on the object's
    ``extensions`` for a layer above to interpret. ``handled_by``: where an extension without read and
    write sides is handled. ``image_types``: MIME types of the images it brings (EXT_texture_webp's)."""

    name: str
    on: str
    read: Callable | None = None
    write: Callable | None = None
    kept: bool = False
    handled_by: str = ""
    doc: str = ""
    image_types: tuple[str, ...] = ()

    def __post_init__(self):
        if self.on not in OBJECT_KINDS:
            raise ConfigError(f"extension {self.name}: {self.on!r} is not one of {OBJECT_KINDS}")
        if (self.read is None) != (self.write is None):
            raise ConfigError(f"extension {self.name} needs both a read and a write side (or neither, with "
                              "handled_by naming where it is handled)")
        if self.read is None and not self.handled_by:
            raise ConfigError(f"extension {self.name} has no read side and names no module that handles it")


_EXTENSIONS: dict[str, GltfExtension] = {}


def register_extension(extension: GltfExtension) -> GltfExtension:
    """Add an extension to the registry (a name already registered is refused)."""
    if extension.name in _EXTENSIONS and _EXTENSIONS[extension.name] != extension:
        raise ConfigError(f"extension {extension.name} is already registered")
    _EXTENSIONS[extension.name] = extension
    return extension


def registered_extensions() -> tuple[GltfExtension, ...]:
    """Every registered extension, in the order registered."""
    return tuple(_EXTENSIONS.values())


def supported_extensions() -> frozenset[str]:
    """The names of the extensions the engine understands (a file may require any of them)."""
    return frozenset(_EXTENSIONS)


def kept_extensions() -> frozenset[str]:
    """The extensions the reader leaves on their object for the layer above."""
    return frozenset(name for name, e in _EXTENSIONS.items() if e.kept)


def extension_image_types() -> tuple[str, ...]:
    """The image MIME types registered extensions bring, beside glTF's PNG and JPEG."""
    return tuple(t for e in _EXTENSIONS.values() for t in e.image_types)


def read_extensions(reader, on: str, obj: dict, pointer: str, fields: dict) -> None:
    """Run the read side of every registered extension of kind ``on`` that ``obj`` (at ``pointer``) has."""
    present = reader.doc.extensions(obj, pointer)
    for name, value in present.items():
        extension = _EXTENSIONS.get(name)
        if extension is not None and extension.on == on and extension.read is not None:
            extension.read(reader, value, f"{pointer}/extensions/{name}", fields)


def write_extensions(writer, on: str, obj, entry: dict) -> None:
    """Put into ``entry`` (a glTF object's JSON) every registered extension of kind ``on`` that ``obj``
    needs, and mark them used."""
    for extension in _EXTENSIONS.values():
        if extension.on != on or extension.write is None:
            continue
        value = extension.write(writer, obj)
        if value is not None:
            entry.setdefault("extensions", {})[extension.name] = value
            writer.used.add(extension.name)


def node_flag_extension(name: str, field: str, key: str, default: bool, doc: str) -> GltfExtension:
    """Register an extension that holds one of a node's flags (a ``Node`` keyword argument ``field``) as
    ``{key: value}``, written only where the node's flag is not ``default`` (what viewers that do not know
    the extension assume)."""
    def read(reader, value: dict, pointer: str, fields: dict) -> None:
        fields[field] = reader.doc.get(value, key, pointer, bool, default)

    def write(writer, node) -> dict | None:
        flag = bool(getattr(node, field))
        return None if flag == default else {key: flag}

    read.__doc__ = f"A node's ``{field}``."
    write.__doc__ = f"``{key}: {str(not default).lower()}`` for a node whose ``{field}`` is not the default."
    return register_extension(GltfExtension(name, "node", read, write, doc=doc))
