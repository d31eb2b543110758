"""DEMOENGINE_physical_camera: a camera's lens for depth of field: sensor
height, focal length, f-number and focus distance (docs/scene-format.md)."""

from __future__ import annotations

import math

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """The lens into a Camera's fields; a sensor height not given follows from the focal length and the
    field of view (the lens of a perspective camera)."""
    doc = reader.doc
    sensor = doc.number(value, "sensorHeight", pointer, None)
    focal = doc.number(value, "focalLength", pointer, None)
    if sensor is None and focal and "fov_y" in fields:
        sensor = 2.0 * focal * math.tan(fields["fov_y"] / 2.0)
    if sensor is not None:
        fields["sensor_height"] = sensor
    fields["f_number"] = doc.number(value, "fNumber", pointer, 2.8)
    fields["focus_distance"] = doc.number(value, "focusDistance", pointer, 10.0)


def write(writer, camera) -> dict | None:
    """A perspective camera's lens (an orthographic camera has none)."""
    if camera.projection != "perspective":
        return None
    return {"focalLength": float(camera.focal_length), "sensorHeight": float(camera.sensor_height),
            "fNumber": float(camera.f_number), "focusDistance": float(camera.focus_distance)}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_physical_camera", "camera", read, write,
                                             doc="a camera's lens, for depth of field"))
