"""DEMOENGINE_light_shadows: whether a light casts shadows, and its shadow
map's size, filter taps, radius and normal bias (docs/scene-format.md)."""

from __future__ import annotations

from ...scene import ShadowSettings
from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A Light's ``cast_shadows`` and ``shadow``."""
    doc = reader.doc
    defaults = ShadowSettings()
    fields["cast_shadows"] = doc.get(value, "castShadows", pointer, bool, False)
    fields["shadow"] = ShadowSettings(doc.integer(value, "mapSize", pointer, defaults.map_size),
                                      doc.integer(value, "samples", pointer, defaults.samples),
                                      doc.number(value, "radius", pointer, defaults.radius),
                                      doc.number(value, "normalBias", pointer, defaults.normal_bias))


def write(writer, light) -> dict | None:
    """The light's shadows, where it casts them or they are not the defaults."""
    if not light.cast_shadows and light.shadow == ShadowSettings():
        return None
    s = light.shadow
    return {"castShadows": bool(light.cast_shadows), "mapSize": int(s.map_size), "samples": int(s.samples),
            "radius": float(s.radius), "normalBias": float(s.normal_bias)}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_light_shadows", "light", read, write,
                                             doc="a light's shadow map"))
