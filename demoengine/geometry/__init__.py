"""Geometry: procedural meshes, transforms and procedural textures, in NumPy
only, so that they work without a GL context."""
