"""KHR_materials_variants: named material variants of one asset (a shoe
in three colourways), the root listing their names and each primitive
mapping some of them to materials. Read into ``Scene.variants`` and each
primitive's ``variants``; ``Scene.select_variant(name)`` (``--variant`` on
the command line, a list in the viewer) draws one. Written back from the
scenes' variants and the primitives' mappings."""

from __future__ import annotations

from .registry import GltfExtension, register_extension

NAME = "KHR_materials_variants"


def variant_names(doc) -> list[str]:
    """The variants' names the file's root lists (an empty list where it has none)."""
    extension = doc.extensions(doc.json, "").get(NAME)
    if extension is None:
        return []
    pointer = f"/extensions/{NAME}"
    entries = doc.get(extension, "variants", pointer, list)
    names = [doc.get(_entry(doc, entries, i, pointer), "name", f"{pointer}/variants/{i}", str)
             for i in range(len(entries))]
    if len(set(names)) != len(names):
        raise doc.error(f"{pointer}/variants", "two variants have the same name", hint="name each variant once")
    return names


def _entry(doc, entries: list, i: int, pointer: str) -> dict:
    if not isinstance(entries[i], dict):
        raise doc.error(f"{pointer}/variants/{i}", "must be an object")
    return entries[i]


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """The primitive's ``variants``: variant name -> its material."""
    doc = reader.doc
    names = variant_names(doc)
    variants = {}
    for m, mapping in enumerate(doc.get(value, "mappings", pointer, list)):
        where = f"{pointer}/mappings/{m}"
        if not isinstance(mapping, dict):
            raise doc.error(where, "must be an object")
        material = reader.material(doc.index(mapping, "material", where, "materials"))
        for v, index in enumerate(doc.get(mapping, "variants", where, list)):
            if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(names):
                raise doc.error(f"{where}/variants/{v}", f"{index!r} is not one of the {len(names)} variants the "
                                f"root's {NAME} lists")
            if names[index] in variants:
                raise doc.error(f"{where}/variants/{v}", f"variant {names[index]!r} is mapped twice")
            variants[names[index]] = material
    fields["variants"] = variants


def write(writer, primitive) -> dict | None:
    """The primitive's mappings, one per material, by the index of each variant in the root's list."""
    if not primitive.variants:
        return None
    by_material: dict[int, list[int]] = {}
    for name, material in primitive.variants.items():
        by_material.setdefault(writer.material(material), []).append(writer.variant_index(name))
    return {"mappings": [{"material": m, "variants": sorted(v)} for m, v in by_material.items()]}


EXTENSION = register_extension(GltfExtension(NAME, "primitive", read, write,
                                             doc="named material variants, one drawn at a time"))
