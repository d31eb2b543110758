"""Reading glTF 2.0 (.gltf and .glb) into the scene graph.

Every value is checked as it is read; a malformed or hostile file gives an
:class:`~demoengine.errors.AssetError` naming the JSON pointer of the
problem, never another exception and never an allocation the file did not
justify (see :class:`~demoengine.io.options.LoadOptions`).
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import AssetError, ConfigError
from ..params import TEXTURE_KINDS, Param
from ..surfaces import PBR, find_surface
from ..scene import (MODES, Animation, AnimationSampler, Camera, Channel, Light, Material, Mesh, Node, Primitive,
                     Scene, ShadowSettings, Skin, SubdivisionSurface, Texture, TextureRef, TextureSampler)
from ..scene.material import decode_image
from ..scene.pose import weight_fractions
from .accessors import Buffers, resolve_uri
from .container import GLB_MAGIC, parse_json, split_glb
from .document import Document
from .extensions import SUPPORTED, pointer_target, warn
from .options import LoadOptions

_WRAP = {33071: "clamp", 33648: "mirror", 10497: "repeat"}
_MIN_FILTERS = {9728: ("nearest", False), 9729: ("linear", False), 9984: ("nearest", True),
                9985: ("linear", True), 9986: ("nearest", True), 9987: ("linear", True)}
_ALPHA = {"OPAQUE": "opaque", "MASK": "mask", "BLEND": "blend"}
_INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
_IMAGE_TYPES = ("image/png", "image/jpeg")


@dataclass
class Asset:
    """Everything a glTF file holds, as scene objects: its scenes (each with
    its own nodes), the default scene's index, and what the file says about
    itself."""

    scenes: list[Scene]
    default_scene: int | None = None
    generator: str = ""
    copyright: str | None = None
    extensions_used: list[str] = field(default_factory=list)
    extensions: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)

    @property
    def scene(self) -> Scene:
        """The default scene, or the first."""
        if not self.scenes:
            raise AssetError("the file holds no scene")
        return self.scenes[self.default_scene or 0]


def read_asset(source: str | Path | bytes, options: LoadOptions = LoadOptions()) -> Asset:
    """Read a .gltf or .glb file (a path, or the bytes of one)."""
    if isinstance(source, (bytes, bytearray)):
        data, where, base = bytes(source), "<bytes>", None
    else:
        path = Path(source)
        where, base = str(path), path.parent
        try:
            size = path.stat().st_size
            if size > options.max_bytes:
                raise AssetError(f"the file has {size} bytes, more than the limit of {options.max_bytes}",
                                 where=where)
            data = path.read_bytes()
        except OSError as exc:
            raise AssetError(f"cannot read the file ({exc.strerror or exc})", where=where) from None
    if data[:4] == GLB_MAGIC.to_bytes(4, "little") or (not isinstance(source, (bytes, bytearray))
                                                        and str(source).lower().endswith(".glb")):
        document, binary = split_glb(data, where)
    else:
        document, binary = parse_json(data, where), None
    return _Reader(Document(document, where), base, binary, options).run()


class _Reader:
    def __init__(self, doc: Document, base: Path | None, binary: bytes | None, options: LoadOptions):
        self.doc = doc
        self.options = options
        self.base = base
        self._check_asset()
        self.buffers = Buffers(doc, base, binary, options)
        self._images: dict[int, tuple[bytes | None, str | None, np.ndarray]] = {}
        self._textures: dict[tuple[int, str], Texture] = {}
        self.materials = [self._material(i, m) for i, m in enumerate(doc.array("materials"))]
        self.meshes = [self._mesh(i, m) for i, m in enumerate(doc.array("meshes"))]
        self.cameras = [self._camera(i, c) for i, c in enumerate(doc.array("cameras"))]
        self.lights = self._lights()
        self._check_node_tree()

    # -- the document ---------------------------------------------------------------
    def _check_asset(self) -> None:
        doc = self.doc
        asset = doc.get(doc.json, "asset", "", dict)
        version = doc.get(asset, "version", "/asset", str)
        major = version.split(".")[0]
        minimum = doc.get(asset, "minVersion", "/asset", str, None)
        if major != "2" or (minimum is not None and minimum.split(".")[0] != "2") or \
                (minimum is not None and minimum != "2.0"):
            raise doc.error("/asset/version", f"glTF {minimum or version} is not supported (only 2.0)")
        for key in ("extensionsUsed", "extensionsRequired"):
            for i, name in enumerate(doc.get(doc.json, key, "", list, [])):
                if not isinstance(name, str):
                    raise doc.error(f"/{key}/{i}", "an extension name must be a string")
        for i, name in enumerate(doc.get(doc.json, "extensionsRequired", "", list, [])):
            if name not in SUPPORTED:
                raise doc.error(f"/extensionsRequired/{i}", f"the file requires extension {name!r}, which the "
                                "engine does not support", hint="supported: " + ", ".join(sorted(SUPPORTED)))
        self.extensions_used = list(doc.get(doc.json, "extensionsUsed", "", list, []))
        for name in self.extensions_used:
            if name not in SUPPORTED:
                warn(f"{doc.where}: extension {name!r} is not understood; where it sits on a node, mesh, "
                     "material, camera, light or scene it is kept for saving, elsewhere it is dropped")

    def _unknown_extensions(self, obj: dict, pointer: str) -> dict:
        return {k: v for k, v in self.doc.extensions(obj, pointer).items() if k not in SUPPORTED}

    def _wrap(self, pointer: str, build):
        """Run a scene constructor, turning its ConfigError into an AssetError at ``pointer``."""
        try:
            return build()
        except ConfigError as exc:
            raise self.doc.error(pointer, exc.what, exc.hint) from None

    # -- images, samplers, textures ----------------------------------------------------
    def _image(self, index: int) -> tuple[bytes | None, str | None, np.ndarray]:
        if index in self._images:
            return self._images[index]
        doc, pointer = self.doc, f"/images/{index}"
        image = doc.array("images")[index]
        mime = doc.get(image, "mimeType", pointer, str, None)
        if "uri" in image and "bufferView" in image:
            raise doc.error(pointer, "an image has a uri or a bufferView, not both")
        if "uri" in image:
            encoded, data_mime = resolve_uri(doc, doc.get(image, "uri", pointer, str), f"{pointer}/uri", self.base,
                                             self.options, self.options.max_bytes)
            mime = mime or data_mime
        else:
            view = doc.index(image, "bufferView", pointer, "bufferViews")
            if mime is None:
                raise doc.error(f"{pointer}/mimeType", "an image in a buffer view needs its mimeType")
            encoded = bytes(self.buffers.view(view)[0])
        if mime is not None and mime not in _IMAGE_TYPES:
            raise doc.error(f"{pointer}/mimeType", f"{mime!r} is not one of {_IMAGE_TYPES}")
        pixels = self._decode(encoded, pointer)
        self._images[index] = (encoded, mime, pixels)
        return self._images[index]

    def _decode(self, encoded: bytes, pointer: str) -> np.ndarray:
        from PIL import Image, UnidentifiedImageError
        try:
            with Image.open(io.BytesIO(encoded)) as header:
                width, height = header.size
        except UnidentifiedImageError:
            raise self.doc.error(pointer, f"the image is not a readable PNG or JPEG (its bytes begin "
                                 f"{encoded[:8]!r})") from None
        except (OSError, ValueError, Image.DecompressionBombError) as exc:
            raise self.doc.error(pointer, f"the image is not a readable PNG or JPEG ({exc})") from None
        if width * height * 4 > self.options.max_bytes:
            raise self.doc.error(pointer, f"a {width}x{height} image exceeds the limit of {self.options.max_bytes} "
                                 "bytes")
        try:
            return decode_image(encoded, f"{self.doc.where} {pointer}")
        except AssetError:
            raise
        except Exception as exc:  # Pillow raises what its decoders raise on damaged data
            raise self.doc.error(pointer, f"the image could not be decoded ({type(exc).__name__}: {exc})") from None

    def _sampler(self, index: int | None) -> TextureSampler:
        if index is None:
            return TextureSampler()
        doc, pointer = self.doc, f"/samplers/{index}"
        sampler = doc.array("samplers")[index]
        mag = doc.get(sampler, "magFilter", pointer, int, 9729)
        minify = doc.get(sampler, "minFilter", pointer, int, 9987)
        if mag not in (9728, 9729):
            raise doc.error(f"{pointer}/magFilter", f"{mag} is not NEAREST (9728) or LINEAR (9729)")
        if minify not in _MIN_FILTERS:
            raise doc.error(f"{pointer}/minFilter", f"{minify} is not a glTF minification filter")
        wraps = []
        for key in ("wrapS", "wrapT"):
            wrap = doc.get(sampler, key, pointer, int, 10497)
            if wrap not in _WRAP:
                raise doc.error(f"{pointer}/{key}", f"{wrap} is not a glTF wrap mode")
            wraps.append(_WRAP[wrap])
        return TextureSampler("nearest" if mag == 9728 else "linear", _MIN_FILTERS[minify][1], *wraps)

    def _texture_ref(self, info: dict, pointer: str, colorspace: str) -> TextureRef:
        doc = self.doc
        if not isinstance(info, dict):
            raise doc.error(pointer, "must be an object")
        index = doc.index(info, "index", pointer, "textures")
        texture = doc.array("textures")[index]
        tp = f"/textures/{index}"
        source = doc.index(texture, "source", tp, "images", None)
        if source is None:
            raise doc.error(tp, "a texture without a source image (or with only an extension's image) cannot be used")
        kind, layers = "2d", None
        layered = doc.extensions(texture, tp).get("DEMOENGINE_texture")
        if layered is not None:
            ep = f"{tp}/extensions/DEMOENGINE_texture"
            kind = doc.get(layered, "kind", ep, str)
            if kind not in TEXTURE_KINDS:
                raise doc.error(f"{ep}/kind", f"{kind!r} is not one of {tuple(TEXTURE_KINDS)}")
            layers = doc.integer(layered, "layers", ep, 6 if kind == "cube" else 1, minimum=1,
                                 maximum=self.options.max_bytes)
        key = (source, colorspace, kind, layers)
        if key not in self._textures:
            encoded, mime, pixels = self._image(source)
            image = doc.array("images")[source]
            if kind != "2d" and len(pixels) % layers:
                raise doc.error(f"/images/{source}", f"an image of {len(pixels)} rows does not stack {layers} "
                                f"layers of a {kind} texture")
            self._textures[key] = self._wrap(tp, lambda: Texture(
                encoded=encoded, mime_type=mime, colorspace=colorspace, kind=kind, layers=layers, decoded=pixels,
                name=str(image.get("name", "")), extras=doc.extras(image, f"/images/{source}")))
        texcoord = doc.integer(info, "texCoord", pointer, 0, maximum=7)
        offset, rotation, scale = (0.0, 0.0), 0.0, (1.0, 1.0)
        transform = doc.extensions(info, pointer).get("KHR_texture_transform")
        if transform is not None:
            tp = f"{pointer}/extensions/KHR_texture_transform"
            offset = tuple(doc.numbers(transform, "offset", tp, 2, [0.0, 0.0]))
            rotation = doc.number(transform, "rotation", tp, 0.0)
            scale = tuple(doc.numbers(transform, "scale", tp, 2, [1.0, 1.0]))
            texcoord = doc.integer(transform, "texCoord", tp, texcoord, maximum=7)
        sampler = self._sampler(doc.index(texture, "sampler", f"/textures/{index}", "samplers", None))
        return TextureRef(self._textures[key], sampler, texcoord, offset, rotation, scale)

    # -- materials ---------------------------------------------------------------------
    def _material(self, index: int, material: dict) -> Material:
        doc, pointer = self.doc, f"/materials/{index}"
        extensions = doc.extensions(material, pointer)
        alpha = doc.get(material, "alphaMode", pointer, str, "OPAQUE")
        if alpha not in _ALPHA:
            raise doc.error(f"{pointer}/alphaMode", f"{alpha!r} is not OPAQUE, MASK or BLEND")
        common = dict(alpha_mode=_ALPHA[alpha], alpha_cutoff=doc.number(material, "alphaCutoff", pointer, 0.5),
                      double_sided=doc.get(material, "doubleSided", pointer, bool, False),
                      name=str(material.get("name", "")), extras=doc.extras(material, pointer),
                      extensions=self._unknown_extensions(material, pointer))
        shadows = extensions.get("DEMOENGINE_material_shadows")
        if shadows is not None:
            common["cast_shadows"] = doc.get(shadows, "castShadows", f"{pointer}/extensions/DEMOENGINE_material_shadows",
                                             bool)
        declared = extensions.get("DEMOENGINE_surface")
        if declared is not None:
            ep = f"{pointer}/extensions/DEMOENGINE_surface"
            name = doc.get(declared, "surface", ep, str)
            surface = find_surface(name)
            if surface is None:
                warn(f"{doc.where} {ep}: surface {name!r} is not registered; its parameters are kept as read")
            params = {}
            for key, value in doc.get(declared, "parameters", ep, dict, {}).items():
                where = f"{ep}/parameters/{key}"
                param = None if surface is None else self._wrap(where, lambda: surface.param(key))
                params[key] = self._parameter_value(value, where, param)
            textures = {}
            for slot, info in doc.get(declared, "textures", ep, dict, {}).items():
                where = f"{ep}/textures/{slot}"
                space = "srgb" if surface is None else self._wrap(where, lambda: surface.slot(slot)).colorspace
                textures[slot] = self._texture_ref(info, where, space)
            return self._wrap(pointer, lambda: Material(name, params, textures, **common))
        doc.get(material, "pbrMetallicRoughness", pointer, dict, {})
        params, textures = {}, {}
        for slot in PBR.textures:
            holder, key = _parent(material, slot.gltf)
            if holder is not None and key in holder:
                info_pointer = f"{pointer}/{slot.gltf}"
                textures[slot.name] = self._texture_ref(doc.get(holder, key, info_pointer.rsplit("/", 1)[0], dict),
                                                        info_pointer, slot.colorspace)
        for param in PBR.params:
            holder, key = _parent(material, param.gltf)
            if holder is not None and key in holder:
                params[param.name] = self._parameter_value(holder[key], f"{pointer}/{param.gltf}", param)
        return self._wrap(pointer, lambda: Material("pbr", params, textures, **common))

    def _parameter_value(self, value, pointer: str, param: Param | None):
        """A parameter's JSON value in its declared type (JSON's own type when undeclared)."""
        kind = param.kind if param is not None else None
        numbers = isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                  for v in value)
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        valid = {"bool": isinstance(value, bool), "enum": isinstance(value, str),
                 "int": isinstance(value, int) and not isinstance(value, bool), "float": number,
                 None: number or numbers or isinstance(value, (bool, str))}.get(kind, numbers)
        if not valid:
            what = param.describe() if param is not None else "a number, an array of numbers, a boolean or a string"
            raise self.doc.error(pointer, f"must be {what}, not {json.dumps(value)[:40]}")
        if param is None:
            return tuple(float(v) for v in value) if isinstance(value, list) else \
                (float(value) if number else value)
        try:
            return param.check(value)
        except ConfigError as exc:
            raise self.doc.error(pointer, exc.what) from None

    # -- meshes --------------------------------------------------------------------
    def _mesh(self, index: int, mesh: dict) -> Mesh:
        doc, pointer = self.doc, f"/meshes/{index}"
        primitives = doc.get(mesh, "primitives", pointer, list)
        if not primitives:
            raise doc.error(f"{pointer}/primitives", "a mesh needs at least one primitive")
        built = [self._primitive(p, f"{pointer}/primitives/{i}") for i, p in enumerate(primitives)]
        extras = doc.extras(mesh, pointer)
        names = extras.pop("targetNames", [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise doc.error(f"{pointer}/extras/targetNames", "must be an array of strings")
        weights = doc.numbers(mesh, "weights", pointer, None, None)
        return self._wrap(pointer, lambda: Mesh(built, name=str(mesh.get("name", "")), weights=weights,
                                                target_names=names, extras=extras,
                                                extensions=self._unknown_extensions(mesh, pointer)))

    def _normalize_weights(self, attributes: dict, pointer: str) -> None:
        """Skin weights whose sum per vertex is not 1 are scaled to it (as float32), with a warning."""
        sets = sorted(int(name[8:]) for name in attributes if name.startswith("WEIGHTS_") and name[8:].isdigit())
        if not sets:
            return
        fractions = [weight_fractions(attributes[f"WEIGHTS_{i}"]) for i in sets]
        total = sum(f.sum(axis=1) for f in fractions)
        tolerance = 2e-3 if any(attributes[f"WEIGHTS_{i}"].dtype.kind in "iu" for i in sets) else 1e-5
        off = np.abs(total - 1.0) > tolerance
        if not off.any():
            return
        if np.any(total[off] <= 0):
            raise self.doc.error(f"{pointer}/WEIGHTS_{sets[0]}", f"{int(np.sum(total <= 0))} vertices have skin "
                                 "weights that sum to zero or less", hint="every vertex needs a positive weight")
        warn(f"{self.doc.where} {pointer}: skin weights of {int(off.sum())} vertices do not sum to 1 "
             f"(up to {float(np.abs(total - 1).max()):.3g} off); they are normalized")
        for i, f in zip(sets, fractions):
            attributes[f"WEIGHTS_{i}"] = (f / total[:, None]).astype(np.float32)

    def _primitive(self, primitive, pointer: str) -> Primitive:
        doc = self.doc
        if not isinstance(primitive, dict):
            raise doc.error(pointer, "must be an object")
        attributes = {}
        for name, accessor in doc.get(primitive, "attributes", pointer, dict).items():
            index = self._checked_index(accessor, f"{pointer}/attributes/{name}", "accessors")
            attributes[name] = self.buffers.accessor(index)
        if "POSITION" not in attributes:
            raise doc.error(f"{pointer}/attributes", "a primitive needs a POSITION attribute")
        self._normalize_weights(attributes, f"{pointer}/attributes")
        indices = None
        if "indices" in primitive:
            index = doc.index(primitive, "indices", pointer, "accessors")
            indices = self.buffers.accessor(index)
            if indices.ndim != 1 or indices.dtype.kind != "u":
                raise doc.error(f"{pointer}/indices", "indices must be a SCALAR of unsigned integers")
        mode = doc.integer(primitive, "mode", pointer, 4, maximum=6)
        material = doc.index(primitive, "material", pointer, "materials", None)
        targets = []
        for t, target in enumerate(doc.get(primitive, "targets", pointer, list, [])):
            if not isinstance(target, dict):
                raise doc.error(f"{pointer}/targets/{t}", "must be an object")
            targets.append({name: self.buffers.accessor(self._checked_index(a, f"{pointer}/targets/{t}/{name}",
                                                                            "accessors"),
                                                        normalize=True).astype(np.float32)
                            for name, a in target.items()})
        extensions = doc.extensions(primitive, pointer)
        subdivision = self._subdivision(extensions.get("DEMOENGINE_subdivision"),
                                        f"{pointer}/extensions/DEMOENGINE_subdivision")
        occlusion = extensions.get("DEMOENGINE_baked_occlusion")
        if occlusion is not None and "_OCCLUSION" not in attributes:
            raise doc.error(f"{pointer}/extensions/DEMOENGINE_baked_occlusion",
                            "baked occlusion needs the primitive's _OCCLUSION attribute")
        return self._wrap(pointer, lambda: Primitive(
            attributes, indices, mode=MODES[mode], material=self.materials[material] if material is not None else None,
            targets=targets, extras=doc.extras(primitive, pointer),
            extensions=self._unknown_extensions(primitive, pointer), subdivision=subdivision,
            baked_occlusion=occlusion))

    def _checked_index(self, value, pointer: str, array: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.doc.error(pointer, "must be an index (an integer)")
        count = len(self.doc.array(array))
        if not 0 <= value < count:
            raise self.doc.error(pointer, f"index {value} is out of range: there are {count} {array}")
        return value

    def _subdivision(self, ext, pointer: str) -> SubdivisionSurface | None:
        if ext is None:
            return None
        doc = self.doc

        def accessor(key, required=True):
            if key not in ext:
                if required:
                    raise doc.error(f"{pointer}/{key}", "a required property is missing")
                return None
            return self.buffers.accessor(self._checked_index(ext[key], f"{pointer}/{key}", "accessors"))
        empty = np.zeros(0)
        return self._wrap(pointer, lambda: SubdivisionSurface(
            accessor("faceCounts"), accessor("faceIndices"),
            edge_creases=_or(accessor("edgeCreases", False), np.zeros((0, 2))),
            edge_sharpness=_or(accessor("edgeSharpness", False), empty),
            vertex_creases=_or(accessor("vertexCreases", False), empty),
            vertex_sharpness=_or(accessor("vertexSharpness", False), empty),
            scheme=doc.get(ext, "scheme", pointer, str, "catmull_clark"),
            boundary=doc.get(ext, "boundary", pointer, str, "edge_only"),
            level=doc.integer(ext, "level", pointer, 2, maximum=8),
            adaptive=doc.get(ext, "adaptive", pointer, bool, False)))

    # -- cameras and lights ----------------------------------------------------------
    def _camera(self, index: int, camera: dict) -> Camera:
        doc, pointer = self.doc, f"/cameras/{index}"
        kind = doc.get(camera, "type", pointer, str)
        if kind not in ("perspective", "orthographic"):
            raise doc.error(f"{pointer}/type", f"{kind!r} is not perspective or orthographic")
        cp = f"{pointer}/{kind}"
        data = doc.get(camera, kind, pointer, dict)
        common = dict(name=str(camera.get("name", "")), extras=doc.extras(camera, pointer),
                      extensions=self._unknown_extensions(camera, pointer))
        if kind == "orthographic":
            return self._wrap(pointer, lambda: Camera(
                "orthographic", xmag=doc.number(data, "xmag", cp), ymag=doc.number(data, "ymag", cp),
                near=doc.number(data, "znear", cp), far=doc.number(data, "zfar", cp), **common))
        fov = doc.number(data, "yfov", cp)
        lens = doc.extensions(camera, pointer).get("DEMOENGINE_physical_camera", {})
        lp = f"{pointer}/extensions/DEMOENGINE_physical_camera"
        sensor = doc.number(lens, "sensorHeight", lp, None)
        focal = doc.number(lens, "focalLength", lp, None)
        if sensor is None:
            sensor = 2.0 * focal * math.tan(fov / 2.0) if focal else 0.024
        return self._wrap(pointer, lambda: Camera(
            "perspective", fov_y=fov, aspect=doc.number(data, "aspectRatio", cp, None),
            near=doc.number(data, "znear", cp), far=doc.number(data, "zfar", cp, None), sensor_height=sensor,
            f_number=doc.number(lens, "fNumber", lp, 2.8), focus_distance=doc.number(lens, "focusDistance", lp, 10.0),
            **common))

    def _lights(self) -> list[Light]:
        doc = self.doc
        root = doc.extensions(doc.json, "").get("KHR_lights_punctual")
        if root is None:
            return []
        lights = []
        for i, light in enumerate(doc.get(root, "lights", "/extensions/KHR_lights_punctual", list)):
            pointer = f"/extensions/KHR_lights_punctual/lights/{i}"
            if not isinstance(light, dict):
                raise doc.error(pointer, "must be an object")
            kind = doc.get(light, "type", pointer, str)
            spot = doc.get(light, "spot", pointer, dict, {}) if kind == "spot" else {}
            shadows = doc.extensions(light, pointer).get("DEMOENGINE_light_shadows", {})
            sp = f"{pointer}/extensions/DEMOENGINE_light_shadows"
            lights.append(self._wrap(pointer, lambda: Light(
                kind, color=tuple(doc.numbers(light, "color", pointer, 3, [1.0, 1.0, 1.0])),
                intensity=doc.number(light, "intensity", pointer, 1.0), range=doc.number(light, "range", pointer, None),
                inner_cone_angle=doc.number(spot, "innerConeAngle", f"{pointer}/spot", 0.0),
                outer_cone_angle=doc.number(spot, "outerConeAngle", f"{pointer}/spot", math.pi / 4),
                cast_shadows=doc.get(shadows, "castShadows", sp, bool, False),
                shadow=ShadowSettings(doc.integer(shadows, "mapSize", sp, 2048), doc.integer(shadows, "samples", sp, 8),
                                      doc.number(shadows, "radius", sp, 1.5), doc.number(shadows, "normalBias", sp, 1.0)),
                name=str(light.get("name", "")), extras=doc.extras(light, pointer),
                extensions=self._unknown_extensions(light, pointer))))
        return lights

    # -- nodes, scenes, animations ---------------------------------------------------
    def _check_node_tree(self) -> None:
        """Children in range, one parent each, no cycles."""
        doc = self.doc
        nodes = doc.array("nodes")
        parent = [-1] * len(nodes)
        self.children = []
        for i, node in enumerate(nodes):
            children = doc.get(node, "children", f"/nodes/{i}", list, [])
            for c, child in enumerate(children):
                self._checked_index(child, f"/nodes/{i}/children/{c}", "nodes")
                if child == i or parent[child] != -1:
                    raise doc.error(f"/nodes/{i}/children/{c}", f"node {child} has more than one parent or is its "
                                    "own child")
                parent[child] = i
            self.children.append(children)
        # With one parent each, a node is on or below a cycle exactly when no root reaches it.
        reached = [False] * len(nodes)
        stack = [i for i, p in enumerate(parent) if p == -1]
        while stack:
            node = stack.pop()
            reached[node] = True
            stack.extend(self.children[node])
        if not all(reached):
            raise doc.error(f"/nodes/{reached.index(False)}", "the node hierarchy has a cycle")
        self.parent = parent

    def run(self) -> Asset:
        doc = self.doc
        scenes_json = doc.array("scenes")
        default = doc.index(doc.json, "scene", "", "scenes", None)
        if not scenes_json and doc.array("nodes"):
            scenes_json = [{"nodes": [i for i, p in enumerate(self.parent) if p == -1]}]
        scenes = [self._scene(i, s) for i, s in enumerate(scenes_json)]
        root = doc.get(doc.json, "asset", "", dict)
        return Asset(scenes, default, str(root.get("generator", "")), root.get("copyright"),
                     self.extensions_used, self._unknown_extensions(doc.json, ""), doc.extras(doc.json, ""))

    def _scene(self, index: int, scene_json: dict) -> Scene:
        doc, pointer = self.doc, f"/scenes/{index}"
        made: dict[int, Node] = {}
        roots = []
        for r, root in enumerate(doc.get(scene_json, "nodes", pointer, list, [])):
            self._checked_index(root, f"{pointer}/nodes/{r}", "nodes")
            if self.parent[root] != -1:
                raise doc.error(f"{pointer}/nodes/{r}", f"node {root} is a child of node {self.parent[root]}, "
                                "not a root")
            roots.append(self._subtree(root, made))
        scene = Scene(roots, name=str(scene_json.get("name", "")))
        scene.extras = doc.extras(scene_json, pointer)
        scene.extensions = self._unknown_extensions(scene_json, pointer)
        for node_index, node in made.items():
            skin = doc.index(doc.array("nodes")[node_index], "skin", f"/nodes/{node_index}", "skins", None)
            if skin is not None:
                node.skin = self._skin(skin, made)
        scene.animations = [self._animation(i, a, made) for i, a in enumerate(doc.array("animations"))]
        return scene

    def _node(self, index: int, made: dict) -> Node:
        doc, pointer = self.doc, f"/nodes/{index}"
        node = doc.array("nodes")[index]
        extensions = doc.extensions(node, pointer)
        mesh = doc.index(node, "mesh", pointer, "meshes", None)
        camera = doc.index(node, "camera", pointer, "cameras", None)
        light = None
        if "KHR_lights_punctual" in extensions:
            light = self._light_index(extensions["KHR_lights_punctual"], pointer)
        visible = doc.get(extensions.get("KHR_node_visibility", {}), "visible",
                          f"{pointer}/extensions/KHR_node_visibility", bool, True)
        transform = {}
        if "matrix" in node:
            if any(k in node for k in ("translation", "rotation", "scale")):
                raise doc.error(pointer, "a node has a matrix or translation/rotation/scale, not both")
            transform["matrix"] = np.asarray(doc.numbers(node, "matrix", pointer, 16)).reshape(4, 4).T
        else:
            transform = {"translation": doc.numbers(node, "translation", pointer, 3, [0.0, 0.0, 0.0]),
                         "rotation": doc.numbers(node, "rotation", pointer, 4, [0.0, 0.0, 0.0, 1.0]),
                         "scale": doc.numbers(node, "scale", pointer, 3, [1.0, 1.0, 1.0])}
            if math.fsum(v * v for v in transform["rotation"]) == 0.0:
                raise doc.error(f"{pointer}/rotation", "the quaternion has zero length")
        built = self._wrap(pointer, lambda: Node(
            str(node.get("name", "")), mesh=self.meshes[mesh] if mesh is not None else None,
            camera=self.cameras[camera] if camera is not None else None,
            light=self.lights[light] if light is not None else None, visible=visible,
            weights=doc.numbers(node, "weights", pointer, None, None), extras=doc.extras(node, pointer),
            extensions=self._unknown_extensions(node, pointer), **transform))
        made[index] = built
        return built

    def _subtree(self, root: int, made: dict) -> Node:
        """Node ``root`` with everything below it, made without recursion
        (files may nest nodes thousands deep)."""
        top = self._node(root, made)
        stack = [root]
        while stack:
            index = stack.pop()
            for child in self.children[index]:
                made[index].add(self._node(child, made))
                stack.append(child)
        return top

    def _light_index(self, ext: dict, pointer: str) -> int:
        lp = f"{pointer}/extensions/KHR_lights_punctual"
        value = self.doc.get(ext, "light", lp, int)
        if not 0 <= value < len(self.lights):
            raise self.doc.error(f"{lp}/light", f"index {value} is out of range: there are {len(self.lights)} lights")
        return value

    def _skin(self, index: int, made: dict) -> Skin:
        doc, pointer = self.doc, f"/skins/{index}"
        skin = doc.array("skins")[index]
        joints = doc.get(skin, "joints", pointer, list)
        if not joints:
            raise doc.error(f"{pointer}/joints", "a skin needs at least one joint")
        nodes = []
        for j, joint in enumerate(joints):
            self._checked_index(joint, f"{pointer}/joints/{j}", "nodes")
            if joint not in made:
                raise doc.error(f"{pointer}/joints/{j}", f"joint node {joint} is not in the scene that uses the skin")
            nodes.append(made[joint])
        matrices = None
        if "inverseBindMatrices" in skin:
            matrices = self.buffers.accessor(doc.index(skin, "inverseBindMatrices", pointer, "accessors"))
            if matrices.shape != (len(joints), 4, 4) or matrices.dtype != np.float32:
                raise doc.error(f"{pointer}/inverseBindMatrices", f"must be {len(joints)} float MAT4s")
        skeleton = doc.index(skin, "skeleton", pointer, "nodes", None)
        return Skin(nodes, matrices, skeleton=made.get(skeleton), name=str(skin.get("name", "")),
                    extras=doc.extras(skin, pointer))

    def _animation(self, index: int, animation: dict, made: dict) -> Animation:
        doc, pointer = self.doc, f"/animations/{index}"
        samplers_json = doc.get(animation, "samplers", pointer, list)
        channels = []
        for c, channel in enumerate(doc.get(animation, "channels", pointer, list)):
            cp = f"{pointer}/channels/{c}"
            if not isinstance(channel, dict):
                raise doc.error(cp, "must be an object")
            sampler_index = doc.get(channel, "sampler", cp, int)
            if not 0 <= sampler_index < len(samplers_json):
                raise doc.error(f"{cp}/sampler", f"index {sampler_index} is out of range: the animation has "
                                f"{len(samplers_json)} samplers")
            target = doc.get(channel, "target", cp, dict)
            bound = self._channel_target(target, f"{cp}/target", made)
            if bound is None:
                continue
            obj, path, width = bound
            sampler = self._animation_sampler(samplers_json[sampler_index], f"{pointer}/samplers/{sampler_index}",
                                              path == "weights", width)
            channels.append(self._wrap(cp, lambda: Channel(sampler, obj, path)))
        return Animation(channels, name=str(animation.get("name", "")), extras=doc.extras(animation, pointer))

    def _channel_target(self, target: dict, pointer: str, made: dict):
        """(object, path, morph target count) a channel drives, or None when it
        cannot be bound in this scene."""
        doc = self.doc
        path = doc.get(target, "path", pointer, str)
        if path == "pointer":
            ext = doc.extensions(target, pointer).get("KHR_animation_pointer")
            if ext is None:
                raise doc.error(f"{pointer}/extensions", "a pointer target needs KHR_animation_pointer")
            json_pointer = doc.get(ext, "pointer", f"{pointer}/extensions/KHR_animation_pointer", str)
            resolved = pointer_target(json_pointer)
            if resolved is None:
                warn(f"{doc.where} {pointer}: animation pointer {json_pointer!r} is not a property the engine "
                     "animates; the channel is dropped")
                return None
            collection, index, scene_path = resolved
            objects = {"nodes": None, "materials": self.materials, "cameras": self.cameras,
                       "lights": self.lights}[collection]
            if objects is None:
                if index not in made:
                    return None
                return made[index], scene_path, self._target_count(index)
            if not 0 <= index < len(objects):
                raise doc.error(f"{pointer}/extensions/KHR_animation_pointer/pointer",
                                f"{json_pointer!r} names {collection} {index}, which does not exist")
            return objects[index], scene_path, 0
        if path not in ("translation", "rotation", "scale", "weights"):
            raise doc.error(f"{pointer}/path", f"{path!r} is not translation, rotation, scale, weights or pointer")
        node = doc.index(target, "node", pointer, "nodes", None)
        if node is None or node not in made:
            return None  # no node, or a node of another scene
        return made[node], path, self._target_count(node)

    def _target_count(self, node: int) -> int:
        mesh = self.doc.array("nodes")[node].get("mesh")
        return self.meshes[mesh].target_count if isinstance(mesh, int) and 0 <= mesh < len(self.meshes) else 0

    def _animation_sampler(self, sampler, pointer: str, weights: bool, width: int) -> AnimationSampler:
        doc = self.doc
        if not isinstance(sampler, dict):
            raise doc.error(pointer, "must be an object")
        times = self.buffers.accessor(doc.index(sampler, "input", pointer, "accessors"))
        if times.ndim != 1 or times.dtype != np.float32:
            raise doc.error(f"{pointer}/input", "keyframe times must be a SCALAR of floats")
        values = self.buffers.accessor(doc.index(sampler, "output", pointer, "accessors"), normalize=True)
        interpolation = doc.get(sampler, "interpolation", pointer, str, "LINEAR")
        if interpolation not in _INTERPOLATIONS:
            raise doc.error(f"{pointer}/interpolation", f"{interpolation!r} is not one of {_INTERPOLATIONS}")
        if weights:
            per_key = (3 if interpolation == "CUBICSPLINE" else 1) * len(times)
            if width < 1 or values.size != per_key * width:
                raise doc.error(f"{pointer}/output", f"{values.size} weights do not fit {len(times)} keys of "
                                f"{max(width, 1)} morph targets")
            values = values.reshape(per_key, width)
        return self._wrap(pointer, lambda: AnimationSampler(times, values.astype(np.float64), interpolation))


def _parent(obj: dict, path: str) -> tuple[dict | None, str]:
    """The object holding the last key of a JSON pointer below ``obj`` (None
    when a step is missing or not an object), and that key."""
    *steps, key = path.split("/")
    for step in steps:
        obj = obj.get(step) if isinstance(obj, dict) else None
    return (obj if isinstance(obj, dict) else None), key


def _or(value, default):
    return default if value is None else value
