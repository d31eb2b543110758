"""Writing the scene graph as glTF 2.0: ``.glb`` (one binary file) or
``.gltf`` (JSON with the buffer in a ``.bin`` beside it, or embedded as a
data URI). pygltflib assembles the container; outputs are written
atomically. What glTF lacks goes into the DEMOENGINE_ extensions, always
optional, so other viewers still open the file."""

from __future__ import annotations

import base64
import functools
import io
from pathlib import Path

import numpy as np

from ..errors import ConfigError, OutputError
from ..output import atomic_path
from ..params import json_value
from ..scene import (MODES, Animation, Camera, Light, Material, Mesh, Node, Primitive, Scene,
                     TextureRef)
from ..scene.timeline import Stage
from ..surfaces import PBR, find_surface
from .accessors import BufferWriter
from .gltf_extensions import write_extensions
from .gltf_extensions.ext_meshopt_compression import NAME as MESHOPT, codec as meshopt_codec
from .gltf_extensions.khr_draco_mesh_compression import NAME as DRACO, decoder as draco_decoder, encoded_primitive
from .gltf_extensions.khr_materials_variants import NAME as VARIANTS
from .gltf_extensions.khr_mesh_quantization import NAME as QUANTIZATION, needs_quantization
from .extensions import target_pointer, warn
from .asset import Asset

_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_WRAP = {"clamp": 33071, "mirror": 33648, "repeat": 10497}
_MIN = {("nearest", False): 9728, ("linear", False): 9729, ("nearest", True): 9986, ("linear", True): 9987}


def save(content: Scene | Asset, path: str | Path, *, embed: bool = False) -> Path:
    """Write a scene (or every scene of an asset) to ``path``: the suffix picks
    ``.glb`` or ``.gltf``; a ``.gltf`` gets its buffer in ``<name>.bin`` beside
    it, or inside the JSON as a data URI with ``embed=True``."""
    destination = Path(path)
    suffix = destination.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise ConfigError(f"cannot tell glTF from the suffix {destination.suffix!r}", where=str(destination),
                          hint="use .glb or .gltf")
    asset = content if isinstance(content, Asset) else Asset([content], 0)
    writer = _Writer()
    document = writer.document(asset)
    blob = writer.buffers.blob()
    if blob:
        document["buffers"] = [{"byteLength": len(blob)}]
        if writer.buffers.fallback_size:  # what meshopt-compressed views decode into: no data of its own
            document["buffers"].append({"byteLength": writer.buffers.fallback_size,
                                        "extensions": {MESHOPT: {"fallback": True}}})
        document["bufferViews"] = writer.buffers.views
        document["accessors"] = writer.buffers.accessors
    if suffix == ".glb":
        # pygltflib lays out the JSON; the chunks are laid out here (its own GLB writer repacks every view
        # into one buffer, which a meshopt fallback buffer must not be, and adds a BIN chunk of 0 bytes)
        _write_bytes(destination, _glb(_container(document).gltf_to_json(separators=(",", ":"), indent=None), blob))
        return destination
    if blob:
        if embed:
            document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
        else:
            binary = destination.with_suffix(".bin")
            document["buffers"][0]["uri"] = binary.name
            _write_bytes(binary, blob)
    _write_bytes(destination, _container(document).gltf_to_json().encode("utf-8"))
    return destination


def _container(document: dict):
    """pygltflib's model of the document, which lays out the JSON and GLB chunks."""
    import warnings

    import pygltflib
    with warnings.catch_warnings():
        # dataclasses_json warns about optional glTF fields left out (an image's uri).
        warnings.simplefilter("ignore", RuntimeWarning)
        gltf = pygltflib.GLTF2.from_dict(document)
    for accessor in gltf.accessors:
        if accessor.bufferView is None:  # a compressed stream's: pygltflib's default byteOffset 0 needs a view
            accessor.byteOffset = None
    return gltf


def _glb(text: str, blob: bytes) -> bytes:
    """A GLB of the JSON chunk, padded with spaces to 4 bytes, and the buffer's BIN chunk where there is
    one, padded with zeros (glTF 2.0, "Binary glTF Layout")."""
    import struct
    data = text.encode("utf-8")
    data += b" " * (-len(data) % 4)
    chunks = struct.pack("<I", len(data)) + b"JSON" + data
    if blob:
        blob += b"\0" * (-len(blob) % 4)
        chunks += struct.pack("<I", len(blob)) + b"BIN\0" + blob
    return b"glTF" + struct.pack("<II", 2, 12 + len(chunks)) + chunks


def _write_bytes(path: Path, payload: bytes) -> None:
    with atomic_path(path) as temporary:
        try:
            temporary.write_bytes(payload)
        except OSError as exc:
            raise OutputError(f"could not write ({exc.strerror or exc})", where=str(path)) from None


def _number_list(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=np.float64).reshape(-1)]


def _unweighted_joints_zeroed(joints: np.ndarray, weights: np.ndarray | None) -> np.ndarray:
    """A JOINTS_n array with 0 wherever its WEIGHTS_n is 0: a joint of no weight changes nothing drawn,
    and glTF asks for 0 there (the Khronos validator's ACCESSOR_JOINTS_USED_ZERO_WEIGHT)."""
    if weights is None or weights.shape != joints.shape:
        return joints
    unweighted = np.asarray(weights) == 0
    if not np.any(unweighted & (joints != 0)):
        return joints
    return np.where(unweighted, 0, joints).astype(joints.dtype)


class _Writer:
    def __init__(self):
        self.buffers = BufferWriter()
        self.used: set[str] = set()
        self.required: set[str] = set()
        self.lists: dict[str, list] = {k: [] for k in ("nodes", "meshes", "materials", "textures", "images",
                                                       "samplers", "cameras", "skins", "animations", "scenes")}
        self.lights: list[dict] = []
        self.variants: list[str] = []  # KHR_materials_variants' names, in the root's order
        self._index: dict[tuple[str, object], int] = {}

    def encoded_image(self, key, payload: bytes, mime_type: str) -> int:
        """The index of an image of ``payload`` as it is (an extension's image: EXT_texture_webp's), once
        per ``key``."""
        return self._add("images", ("encoded", key), lambda: {"bufferView": self.buffers.add_bytes(payload),
                                                               "mimeType": mime_type})

    def _add(self, collection: str, key, build) -> int:
        """The index of ``key`` in ``collection``, building its JSON on first sight."""
        token = (collection, key)
        if token not in self._index:
            self._index[token] = len(self.lists[collection])
            self.lists[collection].append(None)
            self.lists[collection][self._index[token]] = build()
        return self._index[token]

    def variant_index(self, name: str) -> int:
        """The index of material variant ``name`` in the root's list (added where no scene declared it)."""
        if name not in self.variants:
            self.variants.append(name)
        return self.variants.index(name)

    def document(self, asset: Asset) -> dict:
        for scene in asset.scenes:
            for name in scene.variants:
                self.variant_index(name)
        for scene in asset.scenes:
            roots = [self.node(root) for root in scene.roots]
            entry = {"nodes": roots} if roots else {}
            if scene.name:
                entry["name"] = scene.name
            self._extras(entry, scene)
            self.lists["scenes"].append(entry)
        for scene in asset.scenes:
            for node in scene.nodes:
                if node.skin is not None:
                    self.lists["nodes"][self._index[("nodes", id(node))]]["skin"] = self.skin(node.skin)
            for animation in scene.animations:
                self.animation(animation)
            if scene.timeline is not None:
                self.timeline(scene, self.lists["scenes"][asset.scenes.index(scene)])
        self._animated_nodes_as_trs()
        document = {"asset": {"version": "2.0", "generator": "demoengine"}}
        if asset.copyright:
            document["asset"]["copyright"] = asset.copyright
        for name, items in self.lists.items():
            if items:
                document[name] = items
        if asset.default_scene is not None and self.lists["scenes"]:
            document["scene"] = int(asset.default_scene)
        extensions = dict(asset.extensions)
        if self.variants:
            extensions[VARIANTS] = {"variants": [{"name": name} for name in self.variants]}
        if self.lights:
            extensions["KHR_lights_punctual"] = {"lights": self.lights}
            self.used.add("KHR_lights_punctual")
        if extensions:
            document["extensions"] = extensions
        self.used.update(extensions)
        if self.used:
            document["extensionsUsed"] = sorted(self.used)
        if self.required:
            document["extensionsRequired"] = sorted(self.required)
        if asset.extras:
            document["extras"] = asset.extras
        return document

    def _extras(self, entry: dict, obj) -> None:
        extras = getattr(obj, "extras", None)
        if extras:
            entry["extras"] = dict(extras)  # a copy: the writer adds to it (targetNames)
        extensions = getattr(obj, "extensions", None)
        if extensions:
            entry.setdefault("extensions", {}).update(extensions)
            self.used.update(extensions)

    # -- nodes --------------------------------------------------------------------
    def node(self, root: Node) -> int:
        """The index of ``root``, its subtree written below it in depth-first order (without recursion:
        files may nest nodes thousands deep)."""
        order, stack = [], [root]
        while stack:
            node = stack.pop()
            order.append(node)
            stack.extend(reversed(node.children))
        indices = {id(node): self._node_entry(node) for node in order}
        for node in order:
            entry = self.lists["nodes"][indices[id(node)]]
            if node.children and "children" not in entry:
                entry["children"] = [indices[id(child)] for child in node.children]
        return indices[id(root)]

    def _node_entry(self, node: Node) -> int:
        """The index of ``node``'s own entry (its children not yet listed)."""
        def build():
            entry: dict = {}
            if node.name:
                entry["name"] = node.name
            if node.matrix is not None:
                entry["matrix"] = _number_list(node.matrix.T)
            else:
                if np.any(node.translation != 0):
                    entry["translation"] = _number_list(node.translation)
                if np.any(node.rotation != (0, 0, 0, 1)):
                    entry["rotation"] = _number_list(node.rotation)
                if np.any(node.scale != 1):
                    entry["scale"] = _number_list(node.scale)
            if node.mesh is not None:
                entry["mesh"] = self.mesh(node.mesh)
            if node.camera is not None:
                entry["camera"] = self.camera(node.camera)
            if node.weights is not None:
                entry["weights"] = _number_list(node.weights)
            if node.light is not None:
                entry["extensions"] = {"KHR_lights_punctual": {"light": self.light(node.light)}}
            write_extensions(self, "node", node, entry)
            self._extras(entry, node)
            return entry
        return self._add("nodes", id(node), build)

    def _animated_nodes_as_trs(self) -> None:
        """glTF forbids animating the translation, rotation or scale of a node that has a ``matrix``
        (the Khronos validator's ANIMATION_CHANNEL_TARGET_NODE_MATRIX): such nodes are written as the
        matrix's TRS parts, which the channels then replace one by one, as the engine does."""
        from ..geometry.transforms import compose_trs, decompose
        animated = {channel["target"]["node"] for animation in self.lists["animations"]
                    for channel in animation["channels"]
                    if channel["target"].get("path") in ("translation", "rotation", "scale")}
        for index in sorted(animated):
            entry = self.lists["nodes"][index]
            if "matrix" not in entry:
                continue
            matrix = np.array(entry.pop("matrix"), np.float64).reshape(4, 4).T
            translation, rotation, scale = decompose(matrix)
            if not np.allclose(compose_trs(translation, rotation, scale), matrix,
                               atol=1e-6 * max(1.0, float(np.abs(matrix).max()))):
                warn(f"node {entry.get('name', index)!r}: its matrix has shear, which translation, rotation "
                     "and scale cannot hold; it is written without it, as its animation replaces it")
            for key, value, rest in (("translation", translation, (0, 0, 0)), ("rotation", rotation, (0, 0, 0, 1)),
                                     ("scale", scale, (1, 1, 1))):
                if np.any(value != rest):  # as the engine holds it, so the file poses it bit for bit
                    entry[key] = _number_list(value)

    def skin(self, skin) -> int:
        def build():
            entry = {"joints": [self._index[("nodes", id(j))] for j in skin.joints],
                     "inverseBindMatrices": self.buffers.add(skin.inverse_bind_matrices, matrices=True)}
            if skin.skeleton is not None:
                entry["skeleton"] = self._index[("nodes", id(skin.skeleton))]
            if skin.name:
                entry["name"] = skin.name
            self._extras(entry, skin)
            write_extensions(self, "skin", skin, entry)
            return entry
        return self._add("skins", id(skin), build)

    # -- meshes --------------------------------------------------------------------
    def mesh(self, mesh: Mesh) -> int:
        def build():
            entry = {"primitives": [self.primitive(p) for p in mesh.primitives]}
            if mesh.name:
                entry["name"] = mesh.name
            if mesh.weights is not None:
                entry["weights"] = _number_list(mesh.weights)
            self._extras(entry, mesh)
            if mesh.target_names:
                entry.setdefault("extras", {})["targetNames"] = list(mesh.target_names)
            return entry
        return self._add("meshes", id(mesh), build)

    def primitive(self, primitive: Primitive) -> dict:
        draco = self._draco_stream(primitive)
        meshopt = self._meshopt(primitive)
        add = functools.partial(self.buffers.add, meshopt="ATTRIBUTES") if meshopt else self.buffers.add
        attributes = {}
        for name, array in primitive.attributes.items():
            if draco is not None and name in draco[1]:  # in the stream: an accessor that describes it
                attributes[name] = self.buffers.describe(primitive.values(name), bounds=name == "POSITION")
                continue
            normalized = primitive.normalized(name)
            if array.dtype.kind in "iu" and array.dtype.itemsize == 4 and not name.startswith("_"):
                array = primitive.values(name)  # glTF has no 32-bit integer vertex attributes
            elif needs_quantization(name, array, normalized):
                self.used.add(QUANTIZATION)
                self.required.add(QUANTIZATION)
            if name.startswith("JOINTS_"):
                array = _unweighted_joints_zeroed(array, primitive.attributes.get("WEIGHTS_" + name[7:]))
            attributes[name] = add(array, target=_ARRAY_BUFFER, bounds=name == "POSITION", normalized=normalized)
        entry: dict = {"attributes": attributes}
        if primitive.indices is not None:
            triangles = primitive.mode == "triangles" and len(primitive.indices) % 3 == 0
            entry["indices"] = self.buffers.describe(primitive.indices) if draco is not None else \
                self.buffers.add(primitive.indices, target=_ELEMENT_ARRAY_BUFFER, vertex_count=primitive.vertex_count,
                                 meshopt=("TRIANGLES" if triangles else "INDICES") if meshopt else None)
        if primitive.mode != "triangles":
            entry["mode"] = MODES.index(primitive.mode)
        if primitive.base_material is not None:
            entry["material"] = self.material(primitive.base_material)
        if primitive.targets:
            entry["targets"] = [{k: add(v, target=_ARRAY_BUFFER, bounds=k == "POSITION") for k, v in t.items()}
                                for t in primitive.targets]
        write_extensions(self, "primitive", primitive, entry)
        if draco is not None:
            entry.setdefault("extensions", {})[DRACO] = {"bufferView": self.buffers.add_bytes(draco[0]),
                                                         "attributes": draco[1]}
            self.used.add(DRACO)
            self.required.add(DRACO)  # no fallback data is written
        self._extras(entry, primitive)
        return entry

    def _meshopt(self, primitive: Primitive) -> bool:
        """Whether a primitive kept so is written in meshopt-compressed views (EXT_meshopt_compression, the
        extension required: the views point into a buffer without data); without meshoptimizer, plain
        and said."""
        if not _codec_for(primitive, "meshopt", meshopt_codec, "meshoptimizer"):
            return False
        self.used.add(MESHOPT)
        self.required.add(MESHOPT)
        return True

    def _draco_stream(self, primitive: Primitive) -> tuple[bytes, dict] | None:
        """The Draco stream a primitive kept so is written as (KHR_draco_mesh_compression), or None: not
        compressed, or where DracoPy is missing or Draco cannot hold it (written plain, and said)."""
        if not _codec_for(primitive, "draco", draco_decoder, "DracoPy"):
            return None
        stream = encoded_primitive(primitive)
        if stream is None:
            warn(f"primitive {primitive.name!r} ({primitive.mode}) is written uncompressed: a Draco stream holds "
                 "triangles or points in their order", primitive.name)
        return stream

    # -- materials and textures ------------------------------------------------------
    def material(self, material: Material) -> int:
        def build():
            entry: dict = {}
            if material.name:
                entry["name"] = material.name
            if material.alpha_mode != "opaque":
                entry["alphaMode"] = material.alpha_mode.upper()
            if material.alpha_mode == "mask":
                entry["alphaCutoff"] = float(material.alpha_cutoff)
            if material.double_sided:
                entry["doubleSided"] = True
            params, textures = material.params, material.textures
            write_extensions(self, "material", material, entry)
            if material.surface == "pbr" and _gltf_can_hold(params, textures):
                self._pbr_fields(entry, params, textures)
            elif material.surface == "unlit" and set(params) <= {"color"} and set(textures) <= {"color_map"} \
                    and np.all((np.asarray(params.get("color", 1.0)) >= 0) & (np.asarray(params.get("color", 1.0)) <= 1)):
                # KHR_materials_unlit holds it all, over its base colour (which viewers may not combine
                # with another extension: the validator's MULTIPLE_EXTENSIONS)
                self._fallback_fields(entry, find_surface("unlit"), params, textures)
            else:
                surface = find_surface(material.surface)
                declared = {p.name: p for p in surface.params} if surface is not None else {}
                entry.setdefault("extensions", {})["DEMOENGINE_surface"] = {
                    "surface": material.surface,
                    "parameters": {k: json_value(v, declared.get(k)) for k, v in params.items()},
                    "textures": {slot: self.texture_info(ref) for slot, ref in textures.items()}}
                self.used.add("DEMOENGINE_surface")
                self._fallback_fields(entry, surface, params, textures)
            self._extras(entry, material)
            return entry
        return self._add("materials", id(material), build)

    def _pbr_fields(self, entry: dict, params, textures) -> None:
        """The pbr surface as glTF's own material, each value where the declaration says."""
        entry["pbrMetallicRoughness"] = {}
        for slot in PBR.textures:
            if slot.name in textures:
                _place(entry, slot.gltf, self.texture_info(textures[slot.name]))
                self._mark_extension(slot.gltf)
        for param in PBR.params:
            if param.name not in params:
                continue
            if param.gltf.startswith("extensions/") and params[param.name] == param.default:
                continue  # an extension's default: leave the extension out
            _place(entry, param.gltf, json_value(params[param.name], param))
            self._mark_extension(param.gltf)

    def _mark_extension(self, pointer: str) -> None:
        """Record the extension a declaration's glTF pointer lies in (extensions/<name>/...) as used."""
        if pointer.startswith("extensions/"):
            self.used.add(pointer.split("/")[1])

    def _fallback_fields(self, entry: dict, surface, params, textures) -> None:
        """What a viewer without DEMOENGINE_surface shows: the surface's base colour and its map."""
        pbr = {"metallicFactor": 0.0, "roughnessFactor": 0.8}
        if surface is not None and surface.base_color:
            colour = surface.value(params, surface.base_color)
            rgba = list(np.asarray(colour, dtype=np.float64).reshape(-1)) + [1.0]
            pbr["baseColorFactor"] = [min(max(float(c), 0.0), 1.0) for c in rgba[:4]]
        if surface is not None and surface.base_color_map in textures:
            pbr["baseColorTexture"] = self.texture_info(textures[surface.base_color_map])
        entry["pbrMetallicRoughness"] = pbr

    def texture_info(self, ref: TextureRef) -> dict:
        texture = ref.texture

        def build():
            entry = {"source": self.image(texture), "sampler": self.sampler(ref.sampler)}
            write_extensions(self, "texture", texture, entry)
            return entry
        info: dict = {"index": self._add("textures", (id(texture), ref.sampler), build)}
        if ref.texcoord:
            info["texCoord"] = int(ref.texcoord)
        write_extensions(self, "textureInfo", ref, info)
        return info

    def image(self, texture) -> int:
        def build():
            if texture.encoded is not None and texture.mime_type in ("image/png", "image/jpeg"):
                payload, mime = texture.encoded, texture.mime_type
            else:
                payload, mime = _png(texture), "image/png"
            entry = {"bufferView": self.buffers.add_bytes(payload), "mimeType": mime}
            if texture.name:
                entry["name"] = texture.name
            self._extras(entry, texture)
            return entry
        return self._add("images", id(texture), build)

    def sampler(self, sampler) -> int:
        return self._add("samplers", sampler, lambda: {
            "magFilter": 9728 if sampler.filter == "nearest" else 9729,
            "minFilter": _MIN[(sampler.filter, sampler.mipmaps)],
            "wrapS": _WRAP[sampler.wrap_s], "wrapT": _WRAP[sampler.wrap_t]})

    # -- cameras and lights ----------------------------------------------------------
    def camera(self, camera: Camera) -> int:
        def build():
            entry: dict = {"type": camera.projection}
            if camera.projection == "orthographic":
                entry["orthographic"] = {"xmag": float(camera.xmag), "ymag": float(camera.ymag),
                                         "znear": float(camera.near), "zfar": float(camera.far or 1000.0)}
            else:
                perspective = {"yfov": float(camera.fov_y), "znear": float(camera.near)}
                if camera.far is not None:
                    perspective["zfar"] = float(camera.far)
                if camera.aspect is not None:
                    perspective["aspectRatio"] = float(camera.aspect)
                entry["perspective"] = perspective
            write_extensions(self, "camera", camera, entry)
            if camera.name:
                entry["name"] = camera.name
            self._extras(entry, camera)
            return entry
        return self._add("cameras", id(camera), build)

    def light(self, light: Light) -> int:
        token = ("lights", id(light))
        if token not in self._index:
            entry: dict = {"type": light.kind, "color": _number_list(light.color), "intensity": float(light.intensity)}
            if light.range is not None:
                entry["range"] = float(light.range)
            if light.kind == "spot":
                entry["spot"] = {"innerConeAngle": float(light.inner_cone_angle),
                                 "outerConeAngle": float(light.outer_cone_angle)}
            write_extensions(self, "light", light, entry)
            if light.name:
                entry["name"] = light.name
            self._extras(entry, light)
            self._index[token] = len(self.lights)
            self.lights.append(entry)
        return self._index[token]

    # -- animations ------------------------------------------------------------------
    def animation(self, animation) -> None:
        samplers, channels = [], []
        for channel in animation.channels:
            target = self._channel_target(channel)
            if target is None:
                warn(f"animation {animation.name!r}: a channel driving {type(channel.target).__name__}."
                     f"{channel.path} has no glTF name and is not saved")
                continue
            samplers.append(self._sampler_json(channel.sampler, channel.path))
            channels.append({"sampler": len(samplers) - 1, "target": target})
        if channels:
            entry = {"channels": channels, "samplers": samplers}
            if animation.name:
                entry["name"] = animation.name
            self._extras(entry, animation)
            self.lists["animations"].append(entry)

    def timeline(self, scene: Scene, entry: dict) -> None:
        """The scene's timeline: its tracks on the scene's objects as a glTF animation (node transforms
        and KHR_animation_pointer, so other viewers play them), the rest (tracks on the view, events) in
        the scene's DEMOENGINE_timeline, which names that animation."""
        timeline = scene.timeline
        stage = Stage(scene)
        on_objects, on_view = [], []
        for track in timeline.tracks:
            if track.path.startswith("view/"):
                on_view.append(track)
                continue
            channel = stage.channel(track)
            if self._channel_target(channel) is None:
                raise ConfigError("glTF cannot name this property, so the timeline cannot be saved",
                                  where=f"timeline path {track.path!r}")
            on_objects.append(channel)
        extension: dict = {}
        if timeline.name:
            extension["name"] = timeline.name
        if timeline.length is not None:
            extension["length"] = float(timeline.length)
        if on_objects:
            extension["animation"] = len(self.lists["animations"])
            self.animation(Animation(on_objects, name=timeline.name or "timeline"))
        if on_view:
            extension["tracks"] = [{"path": track.path, **self._sampler_json(track.sampler, track.path)}
                                   for track in on_view]
        if timeline.events:
            extension["events"] = [{"time": float(e.time), "path": e.path, "value": json_value(e.value)}
                                   for e in timeline.events]
        entry.setdefault("extensions", {})["DEMOENGINE_timeline"] = extension
        self.used.add("DEMOENGINE_timeline")

    def _sampler_json(self, sampler, path: str) -> dict:
        """A sampler's keys as glTF writes them: float times (with bounds) and outputs, and the interpolation."""
        values = sampler.values.astype(np.float32)
        output = values.reshape(-1) if path.endswith("weights") or values.shape[1] == 1 else values
        return {"input": self.buffers.add(sampler.times.astype(np.float32), bounds=True),
                "output": self.buffers.add(output), "interpolation": sampler.interpolation}

    def _channel_target(self, channel) -> dict | None:
        target, path = channel.target, channel.path
        if isinstance(target, Node):
            index = self._index.get(("nodes", id(target)))
            if index is None:
                return None
            if path in ("translation", "rotation", "scale", "weights"):
                return {"node": index, "path": path}
            return None
        for collection, kind in (("materials", Material), ("cameras", Camera), ("lights", Light)):
            if isinstance(target, kind):
                index = self._index.get((collection, id(target)))
                if index is None:
                    return None
                pbr = not (collection == "materials" and "DEMOENGINE_surface" in
                           self.lists["materials"][index].get("extensions", {}))
                camera_kind = target.projection if collection == "cameras" else "perspective"
                pointer = target_pointer(collection, index, path, pbr=pbr, camera_kind=camera_kind)
                if pointer is None:
                    return None
                self.used.add("KHR_animation_pointer")
                return {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": pointer}}}
        return None


def _codec_for(primitive: Primitive, compression: str, codec, library: str) -> bool:
    """Whether ``primitive`` is kept ``compression``-compressed and its ``codec()`` is installed; where it
    is not installed, the primitive is written uncompressed, and said."""
    if primitive.compression != compression:
        return False
    if codec() is None:
        warn(f"primitive {primitive.name!r} was {compression}-compressed and is written uncompressed: {library} is "
             "not installed (pip install 'demoengine[compression]')", primitive.name)
        return False
    return True


def _gltf_can_hold(params, textures) -> bool:
    """Whether glTF's own material holds every pbr value set: each has a
    place in glTF, and values that live in a texture's info have the texture."""
    slots = {slot.gltf.split("/")[-1]: slot.name for slot in PBR.textures}
    if not set(textures) <= {slot.name for slot in PBR.textures}:
        return False
    for name in params:
        param = next((p for p in PBR.params if p.name == name), None)
        if param is None or not param.gltf:
            return False
        holder = param.gltf.split("/")[0]
        if holder in slots and slots[holder] not in textures:
            return False
    return True


def _place(entry: dict, path: str, value) -> None:
    """Set ``value`` at a JSON pointer below ``entry``, making the objects on the way."""
    *steps, key = path.split("/")
    for step in steps:
        entry = entry.setdefault(step, {})
    entry[key] = value


def _png(texture) -> bytes:
    from PIL import Image
    pixels = np.asarray(texture.stacked())
    if pixels.dtype != np.uint8:
        raise OutputError(f"texture {texture.name!r} holds {pixels.dtype} pixels, which a PNG cannot hold",
                          hint="convert it to uint8, or keep its encoded bytes")
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG")
    return out.getvalue()
