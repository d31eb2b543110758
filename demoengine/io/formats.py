"""The file formats the engine reads and writes, by suffix, in one
registry: glTF 2.0 (read and written), USD (read and written, the ``usd``
extra), and the content tools' formats the ``convert`` extra reads (OBJ,
PLY, STL, OFF through trimesh; FBX, 3DS, DAE through assimp). ``load``,
``save``, ``convert`` and the command line's help all read it, so a new
format is one :func:`register_format` call with its reader or writer.

Every reader gives an :class:`~demoengine.io.asset.Asset`; a converter's
scene becomes an asset of that one scene. ``load`` and ``read_asset`` read
scene files (glTF, USD); a content tool's file is converted first
(``convert``), which reads both. A format's library is imported
only when a file of it is read or written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import AssetError, ConfigError
from .asset import Asset
from .usd_read import USD_FORMATS


@dataclass(frozen=True)
class FileFormat:
    """One format: its name, suffixes (lower case, with the dot), ``read(path, options) -> Asset`` and
    ``write(content, path, embed) -> Path`` (None where the engine does only the other), the package
    extra its library comes with, and whether it is a content tool's format (read by converting it)."""

    name: str
    suffixes: tuple[str, ...]
    read: Callable[..., Asset] | None = None
    write: Callable[..., Path] | None = None
    extra: str | None = None
    converted: bool = False


_FORMATS: dict[str, FileFormat] = {}


def register_format(file_format: FileFormat) -> FileFormat:
    """Add a format to the registry under each of its suffixes (a suffix already taken is refused)."""
    for suffix in file_format.suffixes:
        if not suffix.startswith(".") or suffix != suffix.lower():
            raise ConfigError(f"format {file_format.name!r}: suffix {suffix!r} must be lower case with its dot")
        held = _FORMATS.get(suffix)
        if held is not None and held != file_format:
            raise ConfigError(f"suffix {suffix} is already {held.name}'s", hint="register another suffix")
    for suffix in file_format.suffixes:
        _FORMATS[suffix] = file_format
    return file_format


def file_formats() -> list[FileFormat]:
    """Every registered format, once each, in the order registered."""
    return list(dict.fromkeys(_FORMATS.values()))


def suffixes(*, readable: bool = False, writable: bool = False, converted: bool | None = None) -> tuple[str, ...]:
    """The registered suffixes (those of formats the engine reads, writes, or converts, as asked)."""
    return tuple(s for s, f in _FORMATS.items() if (not readable or f.read) and (not writable or f.write)
                 and (converted is None or f.converted == converted))


def format_of(path: str | Path, *, writing: bool = False, converting: bool = False) -> FileFormat:
    """The format a file's suffix names, able to read it as a scene file (``converting``: or as a
    content tool's file, to convert), or, ``writing``, to write it; an AssetError that lists what
    can be otherwise."""
    suffix = Path(path).suffix.lower()
    found = _FORMATS.get(suffix)
    able = suffixes(writable=True) if writing else suffixes(readable=True, converted=None if converting else False)
    if found is None or suffix not in able:
        doing = "write" if writing else "convert" if converting else "read"
        hint = f"files the engine can {doing}: " + ", ".join(able)
        if found is not None and found.converted and not writing:
            hint = f"{found.name} is a content tool's format: convert it first (demoengine convert {Path(path).name} " \
                   f"{Path(path).stem}.glb)"
        raise AssetError(f"cannot {doing} {suffix or 'files without a suffix'}", where=str(path), hint=hint)
    return found


def describe(*, writing: bool = False, converted: bool | None = False) -> str:
    """The formats for help text, "glTF 2.0 (.gltf, .glb), USD (.usd, ...)": those written, or those read
    (scene files; ``converted`` True: content tools' files; None: both)."""
    chosen = [f for f in file_formats() if (f.write if writing else f.read and converted in (None, f.converted))]
    return ", ".join(f"{f.name} ({', '.join(f.suffixes)})" for f in chosen)


def scene_asset(scene, where: str, generator: str) -> Asset:
    """A converted file's one scene as an asset, with its meshes, materials, cameras and lights."""
    nodes = scene.nodes
    meshes = list({id(n.mesh): n.mesh for n in nodes if n.mesh is not None}.values())
    materials = list({id(p.material): p.material for m in meshes for p in m.primitives
                      if p.material is not None}.values())
    return Asset([scene], 0, generator=generator, meshes=meshes, materials=materials,
                 cameras=[n.camera for n in nodes if n.camera is not None],
                 lights=[n.light for n in nodes if n.light is not None], where=where)


# -- the engine's formats ------------------------------------------------------------------
def _read_gltf(source, options) -> Asset:
    from .gltf_read import read_asset
    return read_asset(source, options)


def _write_gltf(content, path, embed: bool) -> Path:
    from .gltf_write import save
    return save(content, path, embed=embed)


def _read_usd(source, options) -> Asset:
    from .usd_read import read_usd
    return read_usd(source, options)


def _write_usd(content, path, embed: bool) -> Path:
    if embed:
        raise ConfigError("embed puts a .gltf's buffer inside it; USD has no such choice",
                          where=str(path), hint="leave embed out, or write .gltf")
    from .usd_write import write_usd
    return write_usd(content, path)


def _converted(reader: str, generator: str):
    def read(source, options) -> Asset:
        from . import convert
        path = Path(source)
        if path.is_file() and path.stat().st_size > options.max_bytes:
            raise AssetError(f"the file is {path.stat().st_size} bytes, over the limit of {options.max_bytes}",
                             where=str(path), hint="raise LoadOptions.max_bytes if the file is trusted")
        return scene_asset(getattr(convert, reader)(path), str(path), generator)
    return read


GLTF = register_format(FileFormat("glTF 2.0", (".gltf", ".glb"), _read_gltf, _write_gltf))
USD = register_format(FileFormat("USD", USD_FORMATS, _read_usd, _write_usd, extra="usd"))
for _name, _suffixes in (("Wavefront OBJ", (".obj",)), ("PLY", (".ply",)), ("STL", (".stl",)), ("OFF", (".off",))):
    register_format(FileFormat(_name, _suffixes, _converted("trimesh_scene", f"trimesh ({_name})"),
                               extra="convert", converted=True))
for _name, _suffixes in (("FBX", (".fbx",)), ("3DS", (".3ds",)), ("COLLADA", (".dae",))):
    register_format(FileFormat(_name, _suffixes, _converted("assimp_scene", f"assimp ({_name})"),
                               extra="convert", converted=True))
