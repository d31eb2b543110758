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
from pathlib import Path

import numpy as np

from ..errors import AssetError, ConfigError
from ..params import Param
from ..surfaces import PBR, find_surface, surface_names
from ..scene import (MODES, Animation, AnimationSampler, Camera, Channel, Event, Light, Material, Mesh, Node, Primitive,
                     Scene, Skin, Texture, TextureRef, TextureSampler, Timeline,
                     Track)
from .images import decode_image
from ..scene.pose import weight_fractions
from .accessors import ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, SHAPE_TYPES, Buffers, resolve_uri
from .asset import Asset
from .container import Opened, open_container
from .extensions import pointer_target, warn
from .gltf_extensions import extension_image_types, kept_extensions, read_extensions, supported_extensions
from .gltf_extensions.ext_meshopt_compression import NAME as MESHOPT
from .gltf_extensions.khr_draco_mesh_compression import NAME as DRACO, decoded_primitive
from .gltf_extensions.khr_materials_variants import variant_names
from .options import LoadOptions

_WRAP = {33071: "clamp", 33648: "mirror", 10497: "repeat"}
_MIN_FILTERS = {9728: ("nearest", False), 9729: ("linear", False), 9984: ("nearest", True),
                9985: ("linear", True), 9986: ("nearest", True), 9987: ("linear", True)}
_ALPHA = {"OPAQUE": "opaque", "MASK": "mask", "BLEND": "blend"}
_INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
#: What the loader charges its budget for each node and animation channel it makes (their Python
#: objects and arrays, measured with tracemalloc: about 1.5 KB and 0.7 KB).
NODE_BYTES = 2048
CHANNEL_BYTES = 1024
#: The largest position coordinate a file may hold (metres): its square and a view's depths stay finite in float32.
MAX_COORDINATE = 1e18
_IMAGE_TYPES = ("image/png", "image/jpeg")


def read_asset(source: str | Path | bytes, options: LoadOptions = LoadOptions()) -> Asset:
    """Read a .gltf or .glb file (a path, or the bytes of one): the whole
    document is checked (see :mod:`demoengine.io.validation`), then built."""
    return Reader(open_container(source, options), options).asset()


class _Failed(AssetError):
    """Something depends on an object whose own error is already reported."""


class Reader:
    """The validation pass and the build: every object of every top-level
    array is checked in :data:`PASS` order, whether a scene uses it or not,
    then the scenes are built from what was checked. With a ``report`` the
    pass goes on after an error (each object that fails is recorded there
    and left out); without one the first error is raised."""

    def __init__(self, opened: Opened, options: LoadOptions, report=None):
        self.doc = doc = opened.doc
        self.options = options
        self.base = opened.base
        self.report = report
        self.budget = opened.budget
        self.buffers = Buffers(doc, opened.base, opened.binary, options, opened.budget, self.warn_once)
        self._images: dict[int, tuple[bytes, str | None, np.ndarray]] = {}
        self._decoded: dict[tuple, tuple[bytes, str | None, np.ndarray]] = {}  # by source: one decode each
        self._textures: dict[tuple, Texture] = {}
        self._samplers: dict[tuple[int, int], AnimationSampler] = {}
        self._sampler_arrays: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, str]] = {}
        self.checked: dict[str, list] = {name: [] for name, _ in PASS if not name.startswith("/")}
        self.checked["lights"] = []
        self.extensions_used: list[str] = []
        # What the extension registry holds, taken once a file (every object asks)
        self._supported, self._kept = supported_extensions(), kept_extensions()
        self._image_types = _IMAGE_TYPES + extension_image_types()
        self._said: set = set()
        self.default: int | None = None
        self.parent: list[int] | None = None  # set by the hierarchy's check
        self.children: list[list[int]] = []
        for name, check in PASS:
            if name.startswith("/"):
                self._guard(lambda: check(self))
            else:
                self.checked[name] = self._each(name, check)

    # -- running the pass -----------------------------------------------------------
    def _guard(self, work):
        """``work()``, or None with its error recorded when collecting."""
        try:
            return work()
        except AssetError as exc:
            if self.report is None:
                raise
            if not isinstance(exc, _Failed):
                self.report.error(exc)
            return None

    def _each(self, name: str, check) -> list:
        """``check(self, index, item)`` for every item of top-level array ``name``."""
        items = self._guard(lambda: self.doc.array(name)) or []
        return [self._guard(lambda: check(self, i, item)) for i, item in enumerate(items)]

    def _get(self, name: str, index: int):
        """The checked object ``index`` of array ``name``; _Failed when its check failed."""
        value = self.checked[name][index]
        if value is None:
            raise _Failed(f"/{name}/{index} is invalid", pointer=f"/{name}/{index}")
        return value

    def material(self, index: int) -> Material:
        """Material ``index`` as read (for extensions that refer to materials: KHR_materials_variants)."""
        return self._get("materials", index)

    def _warn(self, pointer: str, what: str) -> None:
        warn(f"{self.doc.where} {pointer}: {what}", pointer)

    def warn_once(self, topic: str, pointer: str, what: str) -> None:
        """Warn about ``topic`` the first time it comes up in this file (an extension's missing decoder)."""
        if topic not in self._said:
            self._said.add(topic)
            self._warn(pointer, what)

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
        supported = self._supported
        for i, name in enumerate(doc.get(doc.json, "extensionsRequired", "", list, [])):
            if name not in supported:
                raise doc.error(f"/extensionsRequired/{i}", f"the file requires extension {name!r}, which the "
                                "engine does not support", hint="supported: " + ", ".join(sorted(supported)))
        self.extensions_used = list(doc.get(doc.json, "extensionsUsed", "", list, []))
        for i, name in enumerate(self.extensions_used):
            if name not in supported:
                self._warn(f"/extensionsUsed/{i}", f"extension {name!r} is not understood; where it sits on a node, "
                           "mesh, material, camera, light or scene it is kept for saving, elsewhere it is dropped")

    def _unknown_extensions(self, obj: dict, pointer: str) -> dict:
        return {k: v for k, v in self.doc.extensions(obj, pointer).items()
                if k not in self._supported or k in self._kept}

    def wrap(self, pointer: str, build):
        """Run a scene constructor, turning its ConfigError into an AssetError at ``pointer``."""
        try:
            return build()
        except ConfigError as exc:
            raise self.doc.error(pointer, exc.what, exc.hint) from None

    # -- buffers, images, samplers, textures ------------------------------------------
    def _check_buffer(self, index: int, _) -> memoryview:
        return self.buffers.buffer(index)

    def _check_view(self, index: int, _) -> tuple[memoryview, int | None]:
        return self.buffers.view(index)

    def _check_accessor(self, index: int, _) -> np.ndarray:
        return self.buffers.accessor(index)

    def _image(self, index: int, image: dict) -> tuple[bytes, str | None, np.ndarray]:
        """An image's encoded bytes, MIME type and pixels. Images with the same
        source (one URI, one buffer view) are decoded once and charged once."""
        doc, pointer = self.doc, f"/images/{index}"
        mime = doc.get(image, "mimeType", pointer, str, None)
        if "uri" in image and "bufferView" in image:
            raise doc.error(pointer, "an image has a uri or a bufferView, not both")
        if "uri" in image:
            uri = doc.get(image, "uri", pointer, str)
            source = ("uri", uri)
        else:
            view = doc.index(image, "bufferView", pointer, "bufferViews")
            if mime is None:
                raise doc.error(f"{pointer}/mimeType", "an image in a buffer view needs its mimeType")
            source = ("view", view)
        image_types = self._image_types
        if mime is not None and mime not in image_types:
            raise doc.error(f"{pointer}/mimeType", f"{mime!r} is not one of {image_types}")
        if source not in self._decoded:
            if source[0] == "uri":
                encoded, data_mime = resolve_uri(doc, source[1], f"{pointer}/uri", self.base, self.options,
                                                 self.budget.left)
                self.budget.charge(len(encoded), f"{pointer}/uri", f"image {index}'s file")
                if mime is None and data_mime is not None and data_mime not in image_types:
                    raise doc.error(f"{pointer}/uri", f"an image's data URI has the MIME type {data_mime!r}",
                                    hint="use " + " or ".join(_IMAGE_TYPES) + ", or give the image a mimeType")
                mime = mime or data_mime
            else:
                view_bytes = self.buffers.view(source[1])[0]
                self.budget.charge(len(view_bytes), pointer, f"image {index}'s bytes")
                encoded = bytes(view_bytes)
            self._decoded[source] = (encoded, mime, self._decode(encoded, pointer, index))
        return self._decoded[source]

    def _decode(self, encoded: bytes, pointer: str, index: int) -> np.ndarray:
        from PIL import Image, UnidentifiedImageError
        try:
            with Image.open(io.BytesIO(encoded)) as header:
                width, height = header.size
        except UnidentifiedImageError:
            raise self.doc.error(pointer, f"the image is not a readable PNG or JPEG (its bytes begin "
                                 f"{encoded[:8]!r})") from None
        except (OSError, ValueError, Image.DecompressionBombError) as exc:
            raise self.doc.error(pointer, f"the image is not a readable PNG or JPEG ({exc})") from None
        self.budget.charge(width * height * 4, pointer, f"image {index} ({width}x{height} pixels)")
        try:
            return decode_image(encoded, f"{self.doc.where} {pointer}")
        except AssetError:
            raise
        except Exception as exc:  # Pillow raises what its decoders raise on damaged data
            raise self.doc.error(pointer, f"the image could not be decoded ({type(exc).__name__}: {exc})") from None

    def _sampler(self, index: int, sampler: dict) -> TextureSampler:
        doc, pointer = self.doc, f"/samplers/{index}"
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

    def _texture(self, index: int, texture: dict) -> tuple[int, str, int | None, TextureSampler]:
        """A texture's image, kind ("2d", "cube", ...), layer count and sampler."""
        doc, pointer = self.doc, f"/textures/{index}"
        fields = {"source": doc.index(texture, "source", pointer, "images", None), "kind": "2d", "layers": None}
        read_extensions(self, "texture", texture, pointer, fields)  # an image extension may give the source
        source, kind, layers = fields["source"], fields["kind"], fields["layers"]
        if source is None:
            raise doc.error(pointer, "a texture without a source image (or with only an image of an extension "
                            "the engine does not read) cannot be used")
        rows = len(self._get("images", source)[2])
        if kind != "2d" and rows % layers:
            raise doc.error(f"/images/{source}", f"an image of {rows} rows does not stack {layers} layers of a "
                            f"{kind} texture")
        sampler = doc.index(texture, "sampler", pointer, "samplers", None)
        return source, kind, layers, TextureSampler() if sampler is None else self._get("samplers", sampler)

    def texture_ref(self, info: dict, pointer: str, colorspace: str) -> TextureRef:
        doc = self.doc
        if not isinstance(info, dict):
            raise doc.error(pointer, "must be an object")
        index = doc.index(info, "index", pointer, "textures")
        source, kind, layers, sampler = self._get("textures", index)
        encoded, mime, pixels = self._get("images", source)
        key = (id(pixels), colorspace, kind, layers)  # images of one source share their pixels
        if key not in self._textures:
            image = doc.array("images")[source]
            self._textures[key] = self.wrap(f"/textures/{index}", lambda: Texture(
                encoded=encoded, mime_type=mime, colorspace=colorspace, kind=kind, layers=layers, decoded=pixels,
                name=str(image.get("name", "")), extras=doc.extras(image, f"/images/{source}")))
        fields = {"texcoord": doc.integer(info, "texCoord", pointer, 0, maximum=7)}
        read_extensions(self, "textureInfo", info, pointer, fields)
        return TextureRef(self._textures[key], sampler, **fields)

    # -- materials ---------------------------------------------------------------------
    def _material(self, index: int, material: dict) -> Material:
        """A material: glTF's own (the pbr surface, each value where its declaration says) or another
        surface's (DEMOENGINE_surface); then the material extensions change what they hold (another
        surface for KHR_materials_unlit, castShadows)."""
        doc, pointer = self.doc, f"/materials/{index}"
        alpha = doc.get(material, "alphaMode", pointer, str, "OPAQUE")
        if alpha not in _ALPHA:
            raise doc.error(f"{pointer}/alphaMode", f"{alpha!r} is not OPAQUE, MASK or BLEND")
        fields = dict(alpha_mode=_ALPHA[alpha], alpha_cutoff=doc.number(material, "alphaCutoff", pointer, 0.5),
                      double_sided=doc.get(material, "doubleSided", pointer, bool, False),
                      name=str(material.get("name", "")), extras=doc.extras(material, pointer),
                      extensions=self._unknown_extensions(material, pointer))
        declared = doc.extensions(material, pointer).get("DEMOENGINE_surface")
        if declared is not None:
            surface, params, textures = self._declared_material(declared, f"{pointer}/extensions/DEMOENGINE_surface")
        else:
            surface, params, textures = self._gltf_material(material, pointer)
        fields.update(surface=surface, params=params, textures=textures)
        read_extensions(self, "material", material, pointer, fields)
        return self.wrap(pointer, lambda: Material(fields.pop("surface"), fields.pop("params"),
                                                   fields.pop("textures"), **fields))

    def _declared_material(self, declared: dict, ep: str) -> tuple[str, dict, dict]:
        """A DEMOENGINE_surface material's surface, parameters and textures."""
        doc = self.doc
        name = doc.get(declared, "surface", ep, str)
        surface = find_surface(name)
        if surface is None:  # a material nothing can draw: say so here, where the file is known
            raise doc.error(f"{ep}/surface", f"surface {name!r} is not registered",
                            hint="register it (demoengine.surfaces.register_surface) before loading; "
                                 "surfaces: " + ", ".join(surface_names()))
        params = {}
        for key, value in doc.get(declared, "parameters", ep, dict, {}).items():
            where = f"{ep}/parameters/{key}"
            params[key] = self._parameter_value(value, where, self.wrap(where, lambda: surface.param(key)))
        textures = {}
        for slot, info in doc.get(declared, "textures", ep, dict, {}).items():
            where = f"{ep}/textures/{slot}"
            textures[slot] = self.texture_ref(info, where, self.wrap(where, lambda: surface.slot(slot)).colorspace)
        return name, params, textures

    def _gltf_material(self, material: dict, pointer: str) -> tuple[str, dict, dict]:
        """glTF's own material as the pbr surface: each parameter and texture where its declaration says."""
        doc = self.doc
        doc.get(material, "pbrMetallicRoughness", pointer, dict, {})
        params, textures = {}, {}
        for slot in PBR.textures:
            holder, key = _parent(material, slot.gltf)
            if holder is not None and key in holder:
                info_pointer = f"{pointer}/{slot.gltf}"
                textures[slot.name] = self.texture_ref(doc.get(holder, key, info_pointer.rsplit("/", 1)[0], dict),
                                                        info_pointer, slot.colorspace)
        for param in PBR.params:
            holder, key = _parent(material, param.gltf)
            if holder is not None and key in holder:
                params[param.name] = self._parameter_value(holder[key], f"{pointer}/{param.gltf}", param)
        return "pbr", params, textures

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
        if numbers:
            value = [self.doc.finite(v, f"{pointer}/{i}") for i, v in enumerate(value)]
        elif number:
            self.doc.finite(value, pointer)
        if param is None:
            return tuple(value) if isinstance(value, list) else (float(value) if number else value)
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
        counts = [len(p.get("targets", [])) if isinstance(p, dict) else 0 for p in primitives]
        if len(set(counts)) > 1:
            raise doc.error(f"{pointer}/primitives", f"the primitives have different numbers of morph targets "
                            f"({', '.join(map(str, counts))})", hint="glTF gives every primitive of a mesh the "
                            "same targets, in the same order")
        extras = doc.extras(mesh, pointer)
        names = extras.pop("targetNames", [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise doc.error(f"{pointer}/extras/targetNames", "must be an array of strings")
        weights = doc.numbers(mesh, "weights", pointer, None, None)
        if weights is not None and len(weights) != counts[0]:
            raise doc.error(f"{pointer}/weights", f"{len(weights)} weights for {counts[0]} morph targets")
        return self.wrap(pointer, lambda: Mesh([p for p in built if p is not None], name=str(mesh.get("name", "")),
                                                weights=weights, target_names=names, extras=extras,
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

    def _primitive(self, primitive, pointer: str) -> Primitive | None:
        """The primitive, or None (with a warning) when it has no POSITION, as glTF allows."""
        doc = self.doc
        if not isinstance(primitive, dict):
            raise doc.error(pointer, "must be an object")
        draco = decoded_primitive(self, primitive, pointer) if DRACO in doc.extensions(primitive, pointer) else None
        attributes, normalized = {}, set()
        for name, accessor in doc.get(primitive, "attributes", pointer, dict).items():
            index = doc.reference(accessor, f"{pointer}/attributes/{name}", "accessors")
            if draco is not None and name in draco[0]:
                attributes[name] = draco[0][name]
            else:
                self._check_use(index, f"{pointer}/attributes/{name}", ARRAY_BUFFER)
                attributes[name] = self.buffers.accessor(index)
            if doc.array("accessors")[index].get("normalized") is True:
                normalized.add(name)
        for kind, other in (("JOINTS_", "WEIGHTS_"), ("WEIGHTS_", "JOINTS_")):
            for name in attributes:
                if name.startswith(kind) and other + name[len(kind):] not in attributes:
                    raise doc.error(f"{pointer}/attributes/{name}", f"{name} needs {other}{name[len(kind):]} beside it")
        mode = doc.integer(primitive, "mode", pointer, 4, maximum=6)
        material = doc.index(primitive, "material", pointer, "materials", None)
        indices = None
        if draco is not None and draco[1] is not None:
            indices = draco[1]
        elif "indices" in primitive:
            index = doc.index(primitive, "indices", pointer, "accessors")
            self._check_use(index, f"{pointer}/indices", ELEMENT_ARRAY_BUFFER)
            indices = self.buffers.accessor(index)
            if indices.ndim != 1 or indices.dtype.kind != "u":
                raise doc.error(f"{pointer}/indices", "indices must be a SCALAR of unsigned integers")
        targets = []
        for t, target in enumerate(doc.get(primitive, "targets", pointer, list, [])):
            if not isinstance(target, dict):
                raise doc.error(f"{pointer}/targets/{t}", "must be an object")
            # Targets that share an accessor share its decoded array (no copy per target).
            targets.append({name: self.buffers.accessor(doc.reference(a, f"{pointer}/targets/{t}/{name}", "accessors"),
                                                        normalize=True).astype(np.float32, copy=False)
                            for name, a in target.items()})
        if "POSITION" not in attributes:
            self._warn(f"{pointer}/attributes", "the primitive has no POSITION attribute; it is not drawn")
            return None
        largest = float(np.abs(attributes["POSITION"]).max(initial=0.0))  # integers: at most 65535
        if largest > MAX_COORDINATE:
            raise doc.error(f"{pointer}/attributes/POSITION", f"a position of {largest:.3g}: past "
                            f"{MAX_COORDINATE:g}, squared lengths and view depths overflow float32",
                            hint="a glTF scene is in metres; scale the model down")
        fields = {"attributes": attributes}
        read_extensions(self, "primitive", primitive, pointer, fields)
        del fields["attributes"]
        if targets:  # the renderer's texture of every target's deltas (and its upload copy): charged here,
            # where the file is known, so a few shared accessors cannot make gigabytes at the first frame
            moved = {name for target in targets for name in target if name in ("POSITION", "NORMAL", "TANGENT")}
            self.budget.charge(2 * 12 * len(targets) * len(moved) * len(attributes["POSITION"]), f"{pointer}/targets",
                               f"{len(targets)} morph targets of {len(attributes['POSITION'])} vertices as the "
                               "renderer draws them")
        self._normalize_weights(attributes, f"{pointer}/attributes")
        return self.wrap(pointer, lambda: Primitive(
            attributes, indices, normalized=normalized, mode=MODES[mode], material=None if material is None else self._get("materials", material),
            targets=targets, extras=doc.extras(primitive, pointer),
            extensions=self._unknown_extensions(primitive, pointer),
            compression=self._compression(primitive, pointer), **fields))

    def _compression(self, primitive: dict, pointer: str) -> str | None:
        """How the file keeps a primitive's geometry: in a Draco stream, in meshopt-compressed views, or plain."""
        doc = self.doc
        if DRACO in doc.extensions(primitive, pointer):
            return "draco"
        accessors, views = doc.array("accessors"), doc.array("bufferViews")
        listed = [*primitive.get("attributes", {}).values(), primitive.get("indices")]
        for index in listed:
            view = accessors[index].get("bufferView") if isinstance(index, int) and 0 <= index < len(accessors) else None
            if isinstance(view, int) and 0 <= view < len(views) and MESHOPT in views[view].get("extensions", {}):
                return "meshopt"
        return None

    def _check_use(self, accessor: int, pointer: str, target: int) -> None:
        """An accessor read as vertex data (ARRAY_BUFFER) or as indices sits in a view meant for that."""
        view = self.doc.array("accessors")[accessor].get("bufferView")
        if not isinstance(view, int) or isinstance(view, bool) or not 0 <= view < len(self.doc.array("bufferViews")):
            return  # no view (zeros or sparse), or one the accessor's own check refuses
        said = self.buffers.view_target(view)
        if said is not None and said != target:
            use = "vertex attributes" if target == ARRAY_BUFFER else "indices"
            raise self.doc.error(pointer, f"accessor {accessor} is used for {use}, but buffer view {view} has "
                                 f"target {said}")
        if target == ELEMENT_ARRAY_BUFFER and "byteStride" in self.doc.array("bufferViews")[view]:
            raise self.doc.error(pointer, f"accessor {accessor} is used for indices, but buffer view {view} has a "
                                 "byte stride")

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
            return self.wrap(pointer, lambda: Camera(
                "orthographic", xmag=doc.number(data, "xmag", cp), ymag=doc.number(data, "ymag", cp),
                near=doc.number(data, "znear", cp), far=doc.number(data, "zfar", cp), **common))
        fields = dict(fov_y=doc.number(data, "yfov", cp), aspect=doc.number(data, "aspectRatio", cp, None),
                      near=doc.number(data, "znear", cp), far=doc.number(data, "zfar", cp, None), **common)
        read_extensions(self, "camera", camera, pointer, fields)
        return self.wrap(pointer, lambda: Camera("perspective", **fields))

    def _check_lights(self) -> None:
        doc = self.doc
        root = doc.extensions(doc.json, "").get("KHR_lights_punctual")
        lights = [] if root is None else doc.get(root, "lights", "/extensions/KHR_lights_punctual", list)
        self.checked["lights"] = [self._guard(lambda: self._light(i, light)) for i, light in enumerate(lights)]

    def _light(self, index: int, light) -> Light:
        doc, pointer = self.doc, f"/extensions/KHR_lights_punctual/lights/{index}"
        if not isinstance(light, dict):
            raise doc.error(pointer, "must be an object")
        kind = doc.get(light, "type", pointer, str)
        spot = doc.get(light, "spot", pointer, dict, {}) if kind == "spot" else {}
        fields = dict(color=tuple(doc.numbers(light, "color", pointer, 3, [1.0, 1.0, 1.0])),
                      intensity=doc.number(light, "intensity", pointer, 1.0), range=doc.number(light, "range", pointer,
                                                                                                None),
                      inner_cone_angle=doc.number(spot, "innerConeAngle", f"{pointer}/spot", 0.0),
                      outer_cone_angle=doc.number(spot, "outerConeAngle", f"{pointer}/spot", math.pi / 4),
                      name=str(light.get("name", "")), extras=doc.extras(light, pointer),
                      extensions=self._unknown_extensions(light, pointer))
        read_extensions(self, "light", light, pointer, fields)
        return self.wrap(pointer, lambda: Light(kind, **fields))

    # -- nodes and the node tree -------------------------------------------------------
    def _node_fields(self, index: int, node: dict) -> dict:
        """What a Node is made of (its mesh, camera and light as indices), checked once for every scene."""
        doc, pointer = self.doc, f"/nodes/{index}"
        extensions = doc.extensions(node, pointer)
        mesh = doc.index(node, "mesh", pointer, "meshes", None)
        skin = doc.index(node, "skin", pointer, "skins", None)
        if skin is not None and mesh is None:
            raise doc.error(f"{pointer}/skin", "a node with a skin needs a mesh")
        light = None
        if "KHR_lights_punctual" in extensions:
            light = self._light_index(extensions["KHR_lights_punctual"], pointer)
        fields = dict(name=str(node.get("name", "")), mesh=mesh, camera=doc.index(node, "camera", pointer, "cameras", None),
                      light=light, skin=skin, extras=doc.extras(node, pointer),
                      weights=doc.numbers(node, "weights", pointer, None, None),
                      extensions=self._unknown_extensions(node, pointer))
        read_extensions(self, "node", node, pointer, fields)
        if "matrix" in node:
            if any(k in node for k in ("translation", "rotation", "scale")):
                raise doc.error(pointer, "a node has a matrix or translation/rotation/scale, not both")
            fields["matrix"] = np.asarray(doc.numbers(node, "matrix", pointer, 16)).reshape(4, 4).T
        else:
            fields.update(translation=doc.numbers(node, "translation", pointer, 3, [0.0, 0.0, 0.0]),
                          rotation=doc.numbers(node, "rotation", pointer, 4, [0.0, 0.0, 0.0, 1.0]),
                          scale=doc.numbers(node, "scale", pointer, 3, [1.0, 1.0, 1.0]))
            if math.fsum(v * v for v in fields["rotation"]) == 0.0:
                raise doc.error(f"{pointer}/rotation", "the quaternion has zero length")
        targets = self._target_count(index)
        if fields["weights"] is not None and len(fields["weights"]) != targets:
            raise doc.error(f"{pointer}/weights", f"{len(fields['weights'])} weights for {targets} morph targets "
                            "of its mesh")
        return fields

    def _light_index(self, ext: dict, pointer: str) -> int:
        lp = f"{pointer}/extensions/KHR_lights_punctual"
        value = self.doc.get(ext, "light", lp, int)
        count = len(self.checked["lights"])
        if not 0 <= value < count:
            raise self.doc.error(f"{lp}/light", f"index {value} is out of range: there are {count} lights")
        self.doc.used.setdefault("lights", set()).add(value)
        return value

    def _target_count(self, node: int) -> int:
        """Morph targets of the node's mesh (0 without a mesh); _Failed when the mesh is invalid."""
        mesh = self.doc.array("nodes")[node].get("mesh")
        if not isinstance(mesh, int) or isinstance(mesh, bool) or not 0 <= mesh < len(self.checked["meshes"]):
            return 0
        return self._get("meshes", mesh).target_count

    def _check_node_tree(self) -> None:
        """Children in range, one parent each, no cycles."""
        doc = self.doc
        nodes = doc.array("nodes")
        parent = [-1] * len(nodes)
        children = []
        for i, node in enumerate(nodes):
            listed = doc.get(node, "children", f"/nodes/{i}", list, [])
            for c, child in enumerate(listed):
                doc.reference(child, f"/nodes/{i}/children/{c}", "nodes")
                if child == i or parent[child] != -1:
                    raise doc.error(f"/nodes/{i}/children/{c}", f"node {child} has more than one parent or is its "
                                    "own child")
                parent[child] = i
            children.append(listed)
        # With one parent each, a node is on or below a cycle exactly when no root reaches it.
        reached = [False] * len(nodes)
        stack = [i for i, p in enumerate(parent) if p == -1]
        while stack:
            node = stack.pop()
            reached[node] = True
            stack.extend(children[node])
        if not all(reached):
            raise doc.error(f"/nodes/{reached.index(False)}", "the node hierarchy has a cycle")
        self.parent, self.children = parent, children

    # -- skins and animations, checked apart from any scene ------------------------------
    def _skin_fields(self, index: int, skin: dict) -> tuple[list[int], np.ndarray | None, int | None, dict]:
        """A skin's joint nodes, inverse bind matrices, skeleton root and what its extensions add."""
        doc, pointer = self.doc, f"/skins/{index}"
        joints = doc.get(skin, "joints", pointer, list)
        if not joints:
            raise doc.error(f"{pointer}/joints", "a skin needs at least one joint")
        for j, joint in enumerate(joints):
            doc.reference(joint, f"{pointer}/joints/{j}", "nodes")
        if len(set(joints)) != len(joints):
            raise doc.error(f"{pointer}/joints", "a node is listed twice among the joints")
        matrices = None
        if "inverseBindMatrices" in skin:
            matrices = self.buffers.accessor(doc.index(skin, "inverseBindMatrices", pointer, "accessors"))
            if matrices.shape[1:] != (4, 4) or len(matrices) < len(joints) or matrices.dtype != np.float32:
                raise doc.error(f"{pointer}/inverseBindMatrices", f"must be at least {len(joints)} float MAT4s "
                                f"(one per joint), not {len(matrices)} of "
                                f"{SHAPE_TYPES.get(matrices.shape[1:], 'SCALAR')} {matrices.dtype}")
            if len(matrices) > len(joints):  # glTF allows more; the joints use the first ones
                self._warn(f"{pointer}/inverseBindMatrices", f"{len(matrices)} matrices for {len(joints)} joints: "
                           f"the last {len(matrices) - len(joints)} belong to no joint and are not kept")
                matrices = matrices[:len(joints)]
        fields: dict = {}
        read_extensions(self, "skin", skin, pointer, fields)
        return joints, matrices, doc.index(skin, "skeleton", pointer, "nodes", None), fields

    def _animation_fields(self, index: int, animation: dict) -> list[tuple[AnimationSampler, tuple]]:
        """An animation's channels as (sampler, target): the target is
        ("nodes", node, path) or (collection, index, scene path) for a
        KHR_animation_pointer one. Channels the engine cannot play are
        dropped with a warning."""
        doc, pointer = self.doc, f"/animations/{index}"
        samplers = doc.get(animation, "samplers", pointer, list)
        for s, sampler in enumerate(samplers):  # every sampler, whether a channel uses it or not
            self._keyframes(index, s, sampler)
        channels = []
        for c, channel in enumerate(doc.get(animation, "channels", pointer, list)):
            cp = f"{pointer}/channels/{c}"
            if not isinstance(channel, dict):
                raise doc.error(cp, "must be an object")
            sampler_index = doc.get(channel, "sampler", cp, int)
            if not 0 <= sampler_index < len(samplers):
                raise doc.error(f"{cp}/sampler", f"index {sampler_index} is out of range: the animation has "
                                f"{len(samplers)} samplers")
            target = self._channel_target(doc.get(channel, "target", cp, dict), f"{cp}/target")
            if target is None:
                continue
            width = self._target_count(target[1]) if target[0] == "nodes" and target[2] == "weights" else 0
            if target[0] == "nodes" and target[2] == "weights" and not width:
                raise doc.error(f"{cp}/target", f"the channel drives morph weights of node {target[1]}, whose "
                                "mesh has no morph targets")
            sampler = self._animation_sampler(index, sampler_index, samplers[sampler_index], width)
            expected = _NODE_WIDTHS.get(target[2]) if target[0] == "nodes" else None
            if expected is not None and sampler.width != expected:
                raise doc.error(f"{pointer}/samplers/{sampler_index}/output", f"{target[2]} needs {expected} "
                                f"components per key, the output has {sampler.width}")
            channels.append((sampler, target, cp))
        return channels

    def _channel_target(self, target: dict, pointer: str) -> tuple | None:
        doc = self.doc
        path = doc.get(target, "path", pointer, str)
        if path == "pointer":
            ext = doc.extensions(target, pointer).get("KHR_animation_pointer")
            if ext is None:
                raise doc.error(f"{pointer}/extensions", "a pointer target needs KHR_animation_pointer")
            ep = f"{pointer}/extensions/KHR_animation_pointer"
            json_pointer = doc.get(ext, "pointer", ep, str)
            resolved = pointer_target(json_pointer)
            if resolved is None:
                self._warn(pointer, f"animation pointer {json_pointer!r} is not a property the engine animates; the "
                           "channel is dropped")
                return None
            collection, index, scene_path = resolved
            count = len(doc.array(collection) if collection != "lights" else self.checked["lights"])
            if not 0 <= index < count:
                raise doc.error(f"{ep}/pointer", f"{json_pointer!r} names {collection} {index}, which does not exist")
            return resolved
        if path not in ("translation", "rotation", "scale", "weights"):
            raise doc.error(f"{pointer}/path", f"{path!r} is not translation, rotation, scale, weights or pointer")
        node = doc.index(target, "node", pointer, "nodes", None)
        if node is None:
            return None
        entry = doc.array("nodes")[node]
        if path != "weights" and isinstance(entry, dict) and "matrix" in entry:
            self._warn(pointer, f"the channel drives the {path} of node {node}, which has a matrix: glTF forbids "
                       "animating such a node (the Khronos validator's ANIMATION_CHANNEL_TARGET_NODE_MATRIX); the "
                       "matrix is taken apart into translation, rotation and scale, and the channel replaces its part")
        return "nodes", node, path

    def _keyframes(self, animation: int, index: int, sampler) -> tuple[np.ndarray, np.ndarray, str]:
        """Sampler ``index`` of an animation as (times, outputs, interpolation), checked as far as it can
        be without knowing what it drives."""
        key = (animation, index)
        if key not in self._sampler_arrays:
            self._sampler_arrays[key] = self._read_keyframes(f"/animations/{animation}/samplers/{index}", sampler)
        return self._sampler_arrays[key]

    def _read_keyframes(self, pointer: str, sampler) -> tuple[np.ndarray, np.ndarray, str]:
        """A sampler object's (times, outputs, interpolation): an animation's, or a timeline track's."""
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
        if interpolation == "CUBICSPLINE" and len(times) < 2:
            raise doc.error(f"{pointer}/input", "a CUBICSPLINE sampler needs at least 2 keyframes")
        per_key = (3 if interpolation == "CUBICSPLINE" else 1) * len(times)
        if len(values) % per_key:
            raise doc.error(f"{pointer}/output", f"{len(values)} outputs do not divide among {len(times)} "
                            f"{interpolation} keys")
        return times, values, interpolation

    def _animation_sampler(self, animation: int, index: int, sampler, width: int) -> AnimationSampler:
        """Sampler ``index`` of an animation, made once for each morph-target
        ``width`` it drives (0 for anything but morph weights)."""
        key = (animation, index, width)
        if key not in self._samplers:
            times, values, interpolation = self._keyframes(animation, index, sampler)
            pointer = f"/animations/{animation}/samplers/{index}"
            per_key = (3 if interpolation == "CUBICSPLINE" else 1) * len(times)
            if width:
                if values.size != per_key * width:
                    raise self.doc.error(f"{pointer}/output", f"{values.size} weights do not fit {len(times)} keys "
                                         f"of {width} morph targets")
                values = values.reshape(per_key, width)
            elif len(values) != per_key:
                raise self.doc.error(f"{pointer}/output", f"{interpolation} with {len(times)} keys needs {per_key} "
                                     f"outputs, not {len(values)}")
            self.budget.charge(values.size * 8, f"{pointer}/output", "the keyframes in double precision")
            self._samplers[key] = self.wrap(pointer, lambda: AnimationSampler(times, values.astype(np.float64),
                                                                               interpolation))
        return self._samplers[key]

    def _scene_roots(self, index: int, scene: dict) -> list[int]:
        doc, pointer = self.doc, f"/scenes/{index}"
        roots = doc.get(scene, "nodes", pointer, list, [])
        if self.parent is None:
            raise _Failed("the node hierarchy is invalid", pointer="/nodes")
        for r, root in enumerate(roots):
            doc.reference(root, f"{pointer}/nodes/{r}", "nodes")
            if self.parent[root] != -1:
                raise doc.error(f"{pointer}/nodes/{r}", f"node {root} is a child of node {self.parent[root]}, "
                                "not a root")
        return roots

    def _check_root(self) -> None:
        self.default = self.doc.index(self.doc.json, "scene", "", "scenes", None)

    # -- building ------------------------------------------------------------------------
    def asset(self) -> Asset:
        """The Asset: its scenes built from the checked objects (a file with
        nodes but no scenes gets one scene of its root nodes)."""
        doc = self.doc
        roots = self.checked["scenes"]
        scenes_json = doc.array("scenes")
        if not scenes_json and doc.array("nodes"):  # (no hierarchy when it was invalid: recorded already)
            scenes_json = [{}]
            roots = [None if self.parent is None else [i for i, p in enumerate(self.parent) if p == -1]]
        for i, scene_roots in enumerate(roots):  # every scene's copies charged before any is made
            if scene_roots is not None:
                self._guard(lambda: self._charge_scene(f"/scenes/{i}", scene_roots))
        scenes = [self._guard(lambda: self._scene(i, s, roots[i])) for i, s in enumerate(scenes_json)]
        root = doc.get(doc.json, "asset", "", dict)
        return Asset(scenes, self.default, str(root.get("generator", "")), root.get("copyright"),
                     self.extensions_used, self._unknown_extensions(doc.json, ""), doc.extras(doc.json, ""),
                     meshes=_present(self.checked["meshes"]), materials=_present(self.checked["materials"]),
                     cameras=_present(self.checked["cameras"]), lights=_present(self.checked["lights"]),
                     where=doc.where)

    def _scene(self, index: int, scene_json: dict, roots: list[int] | None) -> Scene:
        doc, pointer = self.doc, f"/scenes/{index}"
        if roots is None:
            raise _Failed(f"{pointer} is invalid", pointer=pointer)
        made: dict[int, Node] = {}
        scene = Scene([self._subtree(root, made) for root in roots], name=str(scene_json.get("name", "")))
        scene.extras = doc.extras(scene_json, pointer)
        scene.variants = variant_names(doc)
        scene.extensions = self._unknown_extensions(scene_json, pointer)
        for node_index, node in made.items():
            skin = self.checked["nodes"][node_index]["skin"]
            if skin is not None:
                node.skin = self._skin(skin, made)
                self._check_joint_indices(self.checked["nodes"][node_index]["mesh"], skin, len(node.skin.joints))
        scene.animations = [self._animation(i, made) for i in range(len(self.checked["animations"]))]
        extension = doc.extensions(scene_json, pointer).get("DEMOENGINE_timeline")
        if extension is not None:
            scene.timeline, played = self._timeline(extension, f"{pointer}/extensions/DEMOENGINE_timeline",
                                                    scene.animations)
            scene.animations = [a for i, a in enumerate(scene.animations) if i != played]
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is what is being looked for
            finite = (np.abs(scene.world) <= MAX_COORDINATE).all(axis=(1, 2))
        if not finite.all():
            node = scene.nodes[int(np.argmin(finite))]
            json_index = next(i for i, n in made.items() if n is node)
            raise doc.error(f"/nodes/{json_index}", f"its world transform overflows float32 (its transforms or its "
                            f"ancestors' multiply to infinity, or past {MAX_COORDINATE:g})")
        return scene

    def _charge_scene(self, pointer: str, roots: list[int]) -> None:
        """Charge the budget for the nodes and animation channels scene ``pointer`` makes: every scene
        gets its own copies, so a small file of many scenes over one big hierarchy multiplies them (a
        75 KB file made 850 MB of nodes in 99 s before this charge refused it)."""
        count, stack = 0, list(roots)
        while stack:
            count += 1
            stack.extend(self.children[stack.pop()])
        channels = sum(len(animation or ()) for animation in self.checked["animations"])
        self.budget.charge(count * NODE_BYTES + channels * CHANNEL_BYTES, pointer,
                           f"the scene's {count} nodes and {channels} animation channels")

    def _timeline(self, extension, pointer: str, animations: list) -> tuple[Timeline, int | None]:
        """A scene's DEMOENGINE_timeline, and the index of the animation holding its tracks on the scene's
        objects (which is the timeline's, not one of the scene's animations)."""
        doc = self.doc
        if not isinstance(extension, dict):
            raise doc.error(pointer, "must be an object")
        played = doc.index(extension, "animation", pointer, "animations", None)
        tracks = [] if played is None else [Track(_named_path(doc, channel, f"/animations/{played}"), channel.sampler)
                                            for channel in animations[played].channels]
        for t, track in enumerate(doc.get(extension, "tracks", pointer, list, [])):
            tp = f"{pointer}/tracks/{t}"
            if not isinstance(track, dict):
                raise doc.error(tp, "must be an object")
            path = doc.get(track, "path", tp, str)
            if not path.startswith("view/"):
                raise doc.error(f"{tp}/path", f"{path!r} is not on the view: tracks on the scene's objects are "
                                "the channels of the timeline's animation")
            times, values, interpolation = self._read_keyframes(tp, track)
            per_key = (3 if interpolation == "CUBICSPLINE" else 1) * len(times)
            tracks.append(Track(path, self.wrap(tp, lambda: AnimationSampler(
                times, values.astype(np.float64).reshape(per_key, -1), interpolation))))
        events = []
        for e, event in enumerate(doc.get(extension, "events", pointer, list, [])):
            ep = f"{pointer}/events/{e}"
            if not isinstance(event, dict) or "value" not in event:
                raise doc.error(ep, "an event is an object with a time, a path and a value")
            events.append(Event(doc.number(event, "time", ep), doc.get(event, "path", ep, str), event["value"]))
        length = doc.number(extension, "length", pointer, None)
        return Timeline(tracks, events, name=doc.get(extension, "name", pointer, str, ""), length=length), played

    def _node(self, index: int, made: dict) -> Node:
        fields = dict(self._get("nodes", index))
        for key, array in (("mesh", "meshes"), ("camera", "cameras"), ("light", "lights")):
            if fields[key] is not None:
                fields[key] = self._get(array, fields[key])
        del fields["skin"]  # bound once the scene's nodes exist
        instances = fields.pop("instance_matrices", None)
        if instances is not None:  # EXT_mesh_gpu_instancing: the mesh drawn by one child node an instance
            mesh, weights = fields.pop("mesh"), fields["weights"]
            fields["children"] = [Node(f"{fields['name']} instance {i}", matrix=m, mesh=mesh, weights=weights)
                                  for i, m in enumerate(instances)]
        made[index] = built = self.wrap(f"/nodes/{index}", lambda: Node(**fields))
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

    def _check_joint_indices(self, mesh: int, skin: int, count: int) -> None:
        """Every JOINTS_n value of mesh ``mesh``'s primitives names one of skin ``skin``'s ``count`` joints
        (the Khronos validator's ACCESSOR_JOINTS_INDEX_OOB; drawing found it, naming no file)."""
        for p, primitive in enumerate(self._get("meshes", mesh).primitives):
            for name, joints in primitive.attributes.items():
                if name.startswith("JOINTS_") and len(joints) and int(joints.max()) >= count:
                    raise self.doc.error(f"/meshes/{mesh}/primitives/{p}/attributes/{name}",
                                         f"joint index {int(joints.max())}, but skin {skin} has {count} joints "
                                         f"(0..{count - 1})")

    def _skin(self, index: int, made: dict) -> Skin:
        joints, matrices, skeleton, fields = self._get("skins", index)
        missing = [j for j in joints if j not in made]
        if missing:
            raise self.doc.error(f"/skins/{index}/joints/{joints.index(missing[0])}",
                                 f"joint node {missing[0]} is not in the scene that uses the skin")
        skin = self.doc.array("skins")[index]
        return Skin([made[j] for j in joints], matrices, skeleton=made.get(skeleton), name=str(skin.get("name", "")),
                    extras=self.doc.extras(skin, f"/skins/{index}"), **fields)

    def _animation(self, index: int, made: dict) -> Animation:
        """Animation ``index`` bound to this scene's nodes (channels on nodes of other scenes are left out)."""
        objects = {"materials": self.checked["materials"], "cameras": self.checked["cameras"],
                   "lights": self.checked["lights"]}
        channels = []
        for sampler, (collection, target, path), pointer in self._get("animations", index):
            if collection == "nodes":
                if target not in made:
                    continue  # a node of another scene
                obj = made[target]
            else:
                obj = objects[collection][target]
                if obj is None:
                    raise _Failed(f"/{collection}/{target} is invalid", pointer=pointer)
            channels.append(self.wrap(pointer, lambda: Channel(sampler, obj, path)))
        animation = self.doc.array("animations")[index]
        return Animation(channels, name=str(animation.get("name", "")),
                         extras=self.doc.extras(animation, f"/animations/{index}"))


#: The validation pass: every top-level array of glTF 2.0 (and the lights of
#: KHR_lights_punctual), in an order where each check finds what it refers
#: to already checked. Entries starting with "/" check one part of the root.
PASS = (
    ("/asset", Reader._check_asset),
    ("buffers", Reader._check_buffer), ("bufferViews", Reader._check_view), ("accessors", Reader._check_accessor),
    ("images", Reader._image), ("samplers", Reader._sampler), ("textures", Reader._texture),
    ("materials", Reader._material), ("meshes", Reader._mesh), ("cameras", Reader._camera),
    ("/extensions/KHR_lights_punctual", Reader._check_lights),
    ("nodes", Reader._node_fields), ("/nodes (the hierarchy)", Reader._check_node_tree),
    ("skins", Reader._skin_fields), ("animations", Reader._animation_fields),
    ("scenes", Reader._scene_roots), ("/scene", Reader._check_root),
)

_NODE_WIDTHS = {"translation": 3, "rotation": 4, "scale": 3}


#: The timeline path collection of each kind of object a channel can drive.
_COLLECTION_OF = ((Node, "nodes"), (Material, "materials"), (Camera, "cameras"), (Light, "lights"))


def _named_path(doc, channel: Channel, pointer: str) -> str:
    """A channel of the timeline's animation as a timeline path, ``<collection>/<name>/<property>``."""
    collection = next(name for kind, name in _COLLECTION_OF if isinstance(channel.target, kind))
    name = channel.target.name
    if not name or "/" in name:
        raise doc.error(pointer, f"a timeline track drives one of the {collection} whose name is {name!r}; a timeline "
                        "names what it drives, so it must have a name without '/'")
    return f"{collection}/{name}/{channel.path}"


def _present(items: list) -> list:
    return [item for item in items if item is not None]


def _parent(obj: dict, path: str) -> tuple[dict | None, str]:
    """The object holding the last key of a JSON pointer below ``obj`` (None
    when a step is missing or not an object), and that key."""
    *steps, key = path.split("/")
    for step in steps:
        obj = obj.get(step) if isinstance(obj, dict) else None
    return (obj if isinstance(obj, dict) else None), key
