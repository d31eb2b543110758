"""glTF files built by hand, byte by byte, so the reader is tested against
layouts written independently of the engine's writer: interleaved views
with strides, normalized integers, sparse accessors, strips, images in data
URIs, files and buffer views, skins, morph targets and animations."""

from __future__ import annotations

import base64
import io
import json
from pathlib import Path

import numpy as np
from PIL import Image

from handmade_gltf import Builder, glb  # noqa: F401  (shared with the benchmarks; tests import them from here)


def png_bytes(pixels: np.ndarray) -> bytes:
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG")
    return out.getvalue()


CHECKER = np.array([[[255, 0, 0, 255], [0, 255, 0, 255]], [[0, 0, 255, 255], [255, 255, 255, 255]]], np.uint8)

# A unit box's 8 corners and 12 triangles; UVs per corner.
BOX_POSITIONS = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)], np.float32)
BOX_INDICES = np.array([0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6,
                        0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3], np.uint8)
BOX_UV = np.array([[0, 0], [255, 0], [0, 255], [255, 255]] * 2, np.uint8)


def textured_box(variant: str, folder: Path) -> Path:
    """A box whose POSITION and normalized-ubyte TEXCOORD_0 interleave in one
    strided view, uint8 indices, a textured material with a texture
    transform, a camera and a light; ``variant`` is "embedded" (data URIs),
    "external" (.bin and .png files) or "binary" (.glb)."""
    b = Builder()
    interleaved = bytearray()
    for p, uv in zip(BOX_POSITIONS, BOX_UV):
        interleaved += p.tobytes() + uv.tobytes() + b"\0\0"  # 12 + 2 + 2 padding = 16-byte stride
    view = b.view(bytes(interleaved), byteStride=16, target=34962)
    position = b.accessor(BOX_POSITIONS, "VEC3", 5126, view=view, count=8,
                          min=[-.5, -.5, -.5], max=[.5, .5, .5])
    texcoord = b.accessor(BOX_UV, "VEC2", 5121, view=view, offset=12, count=8, normalized=True)
    indices = b.accessor(BOX_INDICES, "SCALAR", 5121)
    png = png_bytes(CHECKER)
    if variant == "binary":
        image = {"bufferView": b.view(png), "mimeType": "image/png", "name": "checker"}
    elif variant == "embedded":
        image = {"uri": "data:image/png;base64," + base64.b64encode(png).decode(), "name": "checker"}
    else:
        (folder / "checker image.png").write_bytes(png)
        image = {"uri": "checker%20image.png", "name": "checker"}
    extra = {
        "extensionsUsed": ["KHR_texture_transform", "KHR_lights_punctual", "KHR_materials_emissive_strength"],
        "scene": 0, "scenes": [{"name": "main", "nodes": [0, 1, 2]}],
        "nodes": [{"name": "box", "mesh": 0, "translation": [0, 0.5, 0], "extras": {"note": "kept"}},
                  {"name": "camera", "camera": 0, "translation": [0, 1, 4]},
                  {"name": "lamp", "translation": [1, 3, 1],
                   "extensions": {"KHR_lights_punctual": {"light": 0}}}],
        "meshes": [{"name": "box", "primitives": [{"attributes": {"POSITION": position, "TEXCOORD_0": texcoord},
                                                   "indices": indices, "material": 0}]}],
        "materials": [{"name": "painted", "pbrMetallicRoughness": {
            "baseColorFactor": [1, 0.5, 0.25, 1], "metallicFactor": 0.0, "roughnessFactor": 0.7,
            "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {
                "offset": [0.5, 0], "rotation": 0.25, "scale": [2, 2]}}}},
            "emissiveFactor": [0.1, 0.2, 0.3],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}},
            "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": True}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": 9728, "minFilter": 9986, "wrapS": 33071, "wrapT": 33648}],
        "images": [image],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.05, "zfar": 50.0}}],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "spot", "color": [1, 0.9, 0.8], "intensity": 20, "range": 10,
             "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}]}},
    }
    if variant == "binary":
        path = folder / "box.glb"
        path.write_bytes(glb(b.document(extra), bytes(b.data)))
    elif variant == "embedded":
        path = folder / "box.gltf"
        uri = "data:application/octet-stream;base64," + base64.b64encode(bytes(b.data)).decode()
        path.write_text(json.dumps(b.document(extra, uri)))
    else:
        path = folder / "box.gltf"
        (folder / "box.bin").write_bytes(bytes(b.data))
        path.write_text(json.dumps(b.document(extra, "box.bin")))
    return path


def skinned_strip(folder: Path, extra_matrices: int = 0) -> Path:
    """A strip of 6 vertices bound to two joints, with inverse bind
    matrices (and ``extra_matrices`` more than the joints, which glTF
    allows) and a rotation animation on the second joint."""
    b = Builder()
    positions = np.array([[x, y, 0] for y in (0, 1, 2) for x in (-.5, .5)], np.float32)
    joints = np.array([[0, 0, 0, 0]] * 2 + [[0, 1, 0, 0]] * 2 + [[1, 0, 0, 0]] * 2, np.uint8)
    weights = np.array([[1, 0, 0, 0]] * 2 + [[.5, .5, 0, 0]] * 2 + [[1, 0, 0, 0]] * 2, np.float32)
    ibm = np.stack([np.eye(4), np.eye(4)] + [np.eye(4) * 7] * extra_matrices).astype(np.float32)
    ibm[1, 3, 1] = -1.0  # column-major storage: element [3][1] is translation y of the second matrix
    times = np.array([0, 1, 2], np.float32)
    half = np.sqrt(0.5)
    rotations = np.array([[0, 0, 0, 1], [0, 0, half, half], [0, 0, 1, 0]], np.float32)
    extra = {
        "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "strip", "mesh": 0, "skin": 0}, {"name": "root", "children": [2]},
                  {"name": "tip", "translation": [0, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {
            "POSITION": b.accessor(positions, "VEC3", 5126, min=[-.5, 0, 0], max=[.5, 2, 0]),
            "JOINTS_0": b.accessor(joints, "VEC4", 5121), "WEIGHTS_0": b.accessor(weights, "VEC4", 5126)},
            "mode": 5}]}],
        "skins": [{"joints": [1, 2], "skeleton": 1, "inverseBindMatrices": b.accessor(ibm, "MAT4", 5126)}],
        "animations": [{"name": "bend", "samplers": [{"input": b.accessor(times, "SCALAR", 5126, min=[0], max=[2]),
                                                      "output": b.accessor(rotations, "VEC4", 5126)}],
                        "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}],
    }
    path = folder / ("strip.glb" if not extra_matrices else f"strip-{extra_matrices}.glb")
    path.write_bytes(glb(b.document(extra), bytes(b.data)))
    return path


def morph_and_sparse(folder: Path) -> Path:
    """A triangle with two morph targets, one of them a sparse accessor over
    no buffer view; target names in extras; a weights animation with
    cubic-spline interpolation; a normalized-short rotation output."""
    b = Builder()
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    first = np.array([[0, 0, 1], [0, 0, 1], [0, 0, 1]], np.float32)
    sparse_indices = np.array([2], np.uint16)
    sparse_values = np.array([[0.5, 0.5, 0]], np.float32)
    b.accessors.append({"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0.5, 0.5, 0],
                        "sparse": {"count": 1,
                                   "indices": {"bufferView": b.view(sparse_indices.tobytes()), "componentType": 5123},
                                   "values": {"bufferView": b.view(sparse_values.tobytes())}}})
    sparse_target = len(b.accessors) - 1
    times = b.accessor(np.array([0, 1], np.float32), "SCALAR", 5126, min=[0], max=[1])
    # CUBICSPLINE weights: per key (in-tangents, values, out-tangents), 2 weights each
    weights = np.array([0, 0, 1, 0.5, 0, 0, 0, 0, 0, 1, 0, 0], np.float32)
    extra = {
        "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "morph", "mesh": 0}],
        "meshes": [{"weights": [0.25, 0.5], "extras": {"targetNames": ["lift", "pinch"], "other": 3},
                    "primitives": [{"attributes": {"POSITION": b.accessor(positions, "VEC3", 5126, min=[0, 0, 0],
                                                                          max=[1, 1, 0])},
                                    "targets": [{"POSITION": b.accessor(first, "VEC3", 5126, min=[0, 0, 1],
                                                                        max=[0, 0, 1])},
                                                {"POSITION": sparse_target}]}]}],
        "animations": [{"samplers": [
            {"input": times, "output": b.accessor(weights, "SCALAR", 5126), "interpolation": "CUBICSPLINE"},
            {"input": times, "output": b.accessor(np.array([[0, 0, 0, 32767], [0, 0, 32767, 0]], np.int16), "VEC4", 5122,
                                              normalized=True), "interpolation": "STEP"}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}},
                         {"sampler": 1, "target": {"node": 0, "path": "rotation"}}]}],
    }
    document = b.document(extra)
    path = folder / "morph.glb"
    path.write_bytes(glb(document, bytes(b.data)))
    return path
