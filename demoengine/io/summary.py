"""What a scene file holds, counted: the numbers ``demoengine info FILE``
prints (and, with --json, the keys scripts rely on)."""

from __future__ import annotations

from .asset import Asset
from .gltf_extensions import supported_extensions


def summarize(asset: Asset) -> dict:
    """Counts over every scene of the asset (a library without scenes: over
    its meshes laid side by side), animations of the default scene, the
    default scene's world bounds at rest, and the extensions used: which
    the engine draws (registered, io/gltf_extensions/) and which it only
    keeps or drops."""
    scenes = asset.scenes or [asset.library_scene()]
    nodes = [n for s in scenes for n in s.nodes]
    meshes = {id(n.mesh): n.mesh for n in nodes if n.mesh is not None}
    primitives = [p for m in meshes.values() for p in m.primitives]
    materials = {id(m): m for p in primitives for m in (p.base_material, *p.variants.values()) if m is not None}
    refs = [r for m in materials.values() for r in m.textures.values()]
    skins = {id(n.skin): n.skin for n in nodes if n.skin is not None}
    default = asset.scene if asset.scenes else scenes[0]
    bounds = default.bounds()
    return {
        "scenes": len(asset.scenes),
        "nodes": len(nodes),
        "meshes": len(meshes),
        "primitives": len(primitives),
        "vertices": sum(p.vertex_count for p in primitives),
        "indices": sum(len(p.indices) for p in primitives if p.indices is not None),
        "triangles": sum(p.triangle_count for p in primitives),
        "materials": len(materials),
        "textures": len({(id(r.texture), r.sampler) for r in refs}),
        "images": len({id(r.texture) for r in refs}),
        "cameras": len({id(n.camera) for n in nodes if n.camera is not None}),
        "lights": len({id(n.light) for n in nodes if n.light is not None}),
        "skins": len(skins),
        "joints": [len(s.joints) for s in skins.values()],
        "morph_targets": max((len(p.targets) for p in primitives), default=0),
        "subdivision_surfaces": sum(p.subdivision is not None for p in primitives),
        "variants": list(default.variants),
        "animations": [{"name": a.name, "duration": a.duration, "channels": len(a.channels)}
                       for a in default.animations],
        "extensions_used": sorted(asset.extensions_used),
        "extensions_drawn": sorted(set(asset.extensions_used) & supported_extensions()),
        "extensions_not_drawn": sorted(set(asset.extensions_used) - supported_extensions()),
        "bounds": None if bounds is None else {"min": [float(v) for v in bounds[0]],
                                               "max": [float(v) for v in bounds[1]]},
    }


def node_tree(asset: Asset) -> list[str]:
    """The default scene's hierarchy, one indented line per node."""
    lines = []
    if not asset.scenes:
        return lines

    stack = [(root, 0) for root in reversed(asset.scene.roots)]  # depth first, without recursion
    while stack:
        node, depth = stack.pop()
        carries = [kind for kind, value in (("mesh", node.mesh), ("camera", node.camera), ("light", node.light),
                                            ("skin", node.skin)) if value is not None]
        lines.append("  " * depth + (node.name or "(unnamed)") + (f"  [{', '.join(carries)}]" if carries else ""))
        stack.extend((child, depth + 1) for child in reversed(node.children))
    return lines
