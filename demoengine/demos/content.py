"""Helpers the demos share to turn procedural meshes into scene content."""

from __future__ import annotations

import numpy as np

from ..geometry import primitives, transforms
from ..scene import Material, Mesh, Node, Primitive, SubdivisionSurface, Texture, TextureRef


def smoothstep(edge0, edge1, x):
    """0 at ``edge0``, 1 at ``edge1`` (either order), a smooth cubic between; for numbers and NumPy arrays."""
    t = np.clip((np.asarray(x, dtype=np.float64) - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def primitive_of(mesh: primitives.MeshData, material: Material) -> Primitive:
    """A renderable primitive from a procedural mesh (positions, normals, uv)."""
    return Primitive({"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords},
                     mesh.indices, material=material)


def subdivision_primitive(mesh, material: Material, isolation: int = 3, **attributes) -> Primitive:
    """A box-modelled quad mesh (geometry/modelling.QuadMesh) as a primitive
    drawn as its adaptive Catmull-Clark surface (isolated ``isolation``
    levels deep), its creases kept; its fan triangles are the fallback.
    ``attributes`` are further per-vertex arrays (TEXCOORD_0, _OCCLUSION, joints)."""
    pairs = np.array(list(mesh.creases), dtype=np.uint32).reshape(-1, 2)
    surface = SubdivisionSurface(np.full(len(mesh.quads), 4), mesh.quads.reshape(-1), pairs,
                                 np.array(list(mesh.creases.values()), dtype=np.float32), level=isolation,
                                 adaptive=True)
    return Primitive({"POSITION": mesh.positions.astype(np.float32), **attributes}, surface.triangulate(),
                     material=material, subdivision=surface)


def skeleton(scene, joints) -> list[Node]:
    """Joint nodes from ``joints`` ((name, parent index, rest position), parents first), their roots
    added to ``scene``: each placed at its rest position relative to its parent."""
    nodes: list[Node] = []
    for name, parent, position in joints:
        offset = np.asarray(position) - (np.asarray(joints[parent][2]) if parent >= 0 else 0.0)
        node = Node(name, translation=tuple(offset))
        if parent >= 0:
            nodes[parent].add(node)
        else:
            scene.add(node)
        nodes.append(node)
    return nodes


def inverse_binds(joints) -> np.ndarray:
    """The inverse bind matrices (J, 4, 4) of joints at their rest positions (no rest rotation)."""
    return np.linalg.inv(np.stack([transforms.translation(p) for _, _, p in joints])).astype(np.float32)


def mesh_node(name: str, mesh: primitives.MeshData, material: Material, **node) -> Node:
    """A node carrying one procedural mesh."""
    return Node(name, mesh=Mesh([primitive_of(mesh, material)]), **node)


def looking_at(name: str, eye, target, up=(0.0, 1.0, 0.0), **node) -> Node:
    """A node at ``eye`` whose -Z looks at ``target`` (cameras, lights)."""
    return Node(name, matrix=np.linalg.inv(transforms.look_at(eye, target, up)), **node)


def sky_dome(radius: float, zenith, horizon, below, *, softness: float = 0.08, name: str = "sky",
             texture: Texture | None = None, gain: float = 1.0) -> Node:
    """A backdrop: the inside of a sphere of ``radius`` about the origin drawn unlit, ``zenith`` overhead
    fading to ``horizon`` at the horizon (a haze band just above it) and to ``below`` under it over
    ``softness`` (of the sine of the angle below; linear RGB), casting no shadow: a set's floor then ends
    at a horizon rather than in a void, and a portrait has a place behind it. ``texture`` (over the
    sphere's u around, v down) multiplies the gradient, times ``gain`` (a dim texture's floor lifted
    back: geometry.textures.bokeh). Keep the radius plus the camera's distance from the origin inside
    the camera's far plane, or the dome's far side is clipped (the clear colour shows through, about
    what stands before it)."""
    sphere = primitives.uv_sphere(radius, 48, 24)
    height = sphere.normals[:, 1]
    zenith, horizon, below = (np.asarray(c, np.float64) for c in (zenith, horizon, below))
    up = smoothstep(0.0, 0.55, height)[:, None]
    down = smoothstep(0.0, -softness, height)[:, None]
    color = np.where(height[:, None] >= 0, horizon + (zenith - horizon) * up, horizon + (below - horizon) * down)
    material = Material("unlit", {"color": (gain, gain, gain, 1.0)},
                        {"color_map": TextureRef(texture)} if texture is not None else None, double_sided=True,
                        name=name)
    colors = np.c_[color, np.ones(len(color))].astype(np.float32)
    attributes = {"POSITION": sphere.positions, "COLOR_0": colors, "TEXCOORD_0": sphere.texcoords}
    return Node(name, mesh=Mesh([Primitive(attributes, sphere.indices, material=material)]), cast_shadows=False)
