"""Subdivision surfaces in the renderer: a primitive carrying an adaptive
:class:`~demoengine.scene.subdivision.SubdivisionSurface` is drawn as its
limit surface, tessellated each frame to what the camera sees
(geometry/subdivision/tessellation.py says how, crack-free).

Its control points are posed (morph targets, then skin, as scene/pose.py
does for any mesh; a linear skin alone on the GPU where compute shaders
make the levels), go through the patch table's stencils,
and feed either the GPU's tessellation stages (render/tessellation.py) or,
where the device has none or the view asks for it, the CPU tessellator,
whose triangles are drawn as a mesh. Where the GPU tessellates, compute
shaders apply the stencils and make the levels (render/patch_compute.py),
but on a software rasterizer choosing by triangles (``auto``), whose CPU
makes them. A frame's levels come from its camera;
its shadow passes and redraws draw the same surface. Baked occlusion
(``_OCCLUSION``) is carried through the stencils with the positions;
texture coordinates and colours as face-varying data of the control faces
(linear over each face), from the surface's own face-varying values where
it has them (a colour a face, texture coordinates with seams): each patch
shows its own face's, so a border between two faces' colours stays sharp."""

from __future__ import annotations

import warnings
import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..geometry.subdivision import ControlMesh, build_patch_table
from ..geometry.subdivision.tessellation import TessellationTable, build_tessellation, tessellate, unit_normals
from ..scene import Primitive
from ..scene.pose import influences, joint_matrices, pose
from ..surfaces import get_surface
from ..surfaces.surface import DISPLACEMENT_SLOT
from .resources import RenderWarning
from .patch_compute import SkinnedCage
from .tessellation import TessellatedPatches

#: Triangles a frame's surfaces make from which ``auto`` tessellates on the GPU of a software rasterizer.
#: On llvmpipe at 1280x720 (the CPU's B-spline evaluation compiled) the CPU tessellator's frame was the
#: sooner for the plain Ogre cage up to 199,000 triangles (bench/tessellation.py: 61 ms against 70 at
#: 22,000, 254 against 285 at 199,000), and for the displaced Ogre demo (whose CPU path displaces and
#: makes normals again) up to about 100,000: 163 against 176 ms at 51,000, even at 105,000, 522
#: against 386 at 320,000.
SOFTWARE_GPU_TESSELLATION_FROM = 100_000
#: What the limit surface carries from a control mesh's vertices (the normal and the
#: tangent come from the surface itself).
CARRIED = ("POSITION", "TEXCOORD_0", "COLOR_0", "_OCCLUSION")


def tessellated_attributes(primitive) -> frozenset:
    """The vertex attributes a tessellated primitive's surface hands the fragment stage."""
    def carried(name):  # one value a face corner, or one a vertex
        return name in primitive.subdivision.face_varying or name in primitive.attributes
    names = {"NORMAL"}
    if carried("TEXCOORD_0"):
        names |= {"TEXCOORD_0", "TANGENT"}
    if "_OCCLUSION" in primitive.attributes:
        names.add("_OCCLUSION")
    if carried("COLOR_0"):
        names.add("COLOR_0")
    return frozenset(names)


def _per_corner(primitive, name: str) -> np.ndarray | None:
    """The surface's ``name`` one value a face corner (sum of counts, width), float64: its face-varying
    values, else its vertices' at each corner; None where it has neither."""
    given = primitive.subdivision.face_varying.get(name)
    if given is None and name in primitive.attributes:
        given = np.asarray(primitive.values(name), np.float64)[primitive.subdivision.face_indices.astype(np.int64)]
    return None if given is None else np.asarray(given, np.float64)


def _texcoords(primitive) -> np.ndarray | None:
    """The surface's texture coordinates one a face corner (sum of counts, 2), seams and all; or None."""
    given = _per_corner(primitive, "TEXCOORD_0")
    return None if given is None else given[:, :2]


def _colors(primitive) -> np.ndarray | None:
    """The surface's colours one a face corner (sum of counts, 4); None without colours."""
    given = _per_corner(primitive, "COLOR_0")
    if given is None:
        return None
    return given if given.shape[1] == 4 else np.concatenate([given, np.ones((len(given), 1))], axis=1)


def control_mesh(primitive) -> ControlMesh:
    """The control mesh of a primitive's subdivision surface, over its rest positions."""
    surface = primitive.subdivision
    edges = (surface.edge_creases.astype(np.int64), surface.edge_sharpness) if len(surface.edge_creases) else None
    vertices = (surface.vertex_creases.astype(np.int64), surface.vertex_sharpness) \
        if len(surface.vertex_creases) else None
    return ControlMesh(surface.face_counts, surface.face_indices, primitive.values("POSITION"),
                       boundary=surface.boundary, edge_creases=edges, vertex_creases=vertices)


@dataclass(frozen=True)
class SurfaceTables:
    """A subdivision primitive's tables, made once per layout: its tessellation
    (patch table included) and its texture coordinates (P, 4, 2) and colours
    (P, 4, 4) at every patch's corners, face-varying, or None."""

    tessellation: TessellationTable
    texcoords: np.ndarray | None
    colors: np.ndarray | None = None


#: Every subdivision primitive's tables, by id: (weakref, what they were made from, SurfaceTables).
_TABLES: dict[int, tuple] = {}


def surface_tables(primitive) -> SurfaceTables:
    """The tables of ``primitive``'s subdivision surface (its ``level`` is the
    isolation level), made once and kept while the primitive lives, so every
    renderer and a demo's bake share them. They read the surface's topology
    and the texture coordinates alone (stencil weights do not depend on
    positions), so other attributes may come and go."""
    versions = tuple(name in primitive.attributes and primitive.attribute_version(name)
                     for name in ("TEXCOORD_0", "COLOR_0"))
    key = (id(primitive.subdivision), primitive.vertex_count, versions,
           tuple((name, id(values)) for name, values in primitive.subdivision.face_varying.items()))
    held = _TABLES.get(id(primitive))
    if held is not None and held[0]() is primitive and held[1] == key:
        return held[2]
    if held is None:
        weakref.finalize(primitive, _TABLES.pop, id(primitive), None)
    tables = _build_tables(primitive)
    _TABLES[id(primitive)] = (weakref.ref(primitive), key, tables)
    return tables


def _build_tables(primitive) -> SurfaceTables:
    mesh = control_mesh(primitive)
    table = build_patch_table(mesh, max(1, int(primitive.subdivision.level)))
    corners = colors = None
    per_corner = _texcoords(primitive)
    if per_corner is not None:
        corners = np.concatenate(table.face_varying(per_corner))
    per_corner = _colors(primitive)
    if per_corner is not None:
        colors = np.concatenate(table.face_varying(per_corner))
    return SurfaceTables(build_tessellation(table, mesh.level(0)), corners, colors)


def rest_values(primitive) -> np.ndarray:
    """The control vertices at rest: position and the baked occlusion (1 where there is none), (V, 4)."""
    positions = np.asarray(primitive.values("POSITION"), np.float64)
    occlusion = primitive.attributes.get("_OCCLUSION")
    occlusion = np.ones(len(positions)) if occlusion is None else np.asarray(occlusion, np.float64).reshape(-1)
    return np.concatenate([positions, occlusion[:, None]], axis=1)


def control_values(node, primitive) -> np.ndarray:
    """The control vertices as the frame poses them on the CPU: ``rest_values`` with the position
    deformed at ``node`` (morph targets, then skin), (V, 4)."""
    values = rest_values(primitive)
    if node.skin is not None or primitive.targets:
        values[:, :3] = pose(node, primitive, ("POSITION",))["POSITION"]
    return values


def gpu_control_values(node, primitive):
    """The control values as the GPU poses them: a linear skin without morph targets as a
    SkinnedCage (this frame's joint matrices; the rest values and influences uploaded once a
    version), anything else (dual quaternions, morph targets) posed on the CPU (``control_values``)."""
    if node.skin is None or node.skin.method != "linear" or primitive.targets:
        return control_values(node, primitive)
    key = (id(primitive), *(primitive.attribute_version(name) if name in primitive.attributes else None
                            for name in ("POSITION", "_OCCLUSION", "JOINTS_0", "WEIGHTS_0", "JOINTS_1", "WEIGHTS_1")))
    return SkinnedCage(key, lambda: (rest_values(primitive), *influences(primitive)), joint_matrices(node))


@dataclass
class TessellatedDraw:
    """One drawable's surface this frame: the GPU's patches to draw, or the
    CPU's triangles as a primitive; and how many triangles it makes (on the
    GPU: what its tessellator makes of every patch, before the control stage
    drops the patches outside a pass's frustum or facing away; a frame late
    where the GPU made the levels)."""

    patches: TessellatedPatches | None
    mesh: Primitive | None
    triangles: int


class SubdivisionDraws:
    """A renderer's subdivision surfaces: each primitive's tables and each
    drawable's GPU patches, kept while their scene data lives."""

    def __init__(self, device):
        self.device = device
        self._patches: dict[tuple, tuple] = {}  # (id(node), id(primitive)) -> (weakrefs, TessellatedPatches)
        caps = device.capabilities
        self.gpu_capable = bool(caps.tessellation and caps.compute)
        self._warned: set[int] = set()

    def uses_gpu(self, options, triangles: int | None = None) -> bool:
        """Whether a view with these TessellationOptions tessellates on the GPU here, for a frame whose
        surfaces make ``triangles`` (None: not known yet). ``auto`` takes the GPU where it can, but
        on a software rasterizer only from SOFTWARE_GPU_TESSELLATION_FROM triangles a frame: below it
        the CPU tessellator's mesh draws sooner there (bench/tessellation.py)."""
        if options.method == "gpu" and not self.gpu_capable:
            raise ConfigError("the view asks for GPU tessellation, which this device lacks",
                              where=self.device.capabilities.renderer, hint="tessellation method 'auto' or 'cpu'")
        if options.method != "auto":
            return options.method == "gpu"
        software = self.device.capabilities.is_software
        return self.gpu_capable and (not software or triangles is None or triangles >= SOFTWARE_GPU_TESSELLATION_FROM)

    def tables(self, primitive) -> SurfaceTables:
        """The primitive's tables (``surface_tables``), saying once what its surface cannot carry."""
        dropped = sorted(set(primitive.attributes) - set(CARRIED) - {"NORMAL", "TANGENT", "JOINTS_0", "WEIGHTS_0",
                                                                     "JOINTS_1", "WEIGHTS_1"})
        if dropped and id(primitive) not in self._warned:
            self._warned.add(id(primitive))
            warnings.warn(f"primitive {primitive.name!r} is drawn as its subdivision surface, which carries "
                          f"{list(CARRIED)} from its control vertices; {dropped} are not drawn", RenderWarning,
                          stacklevel=5)
        return surface_tables(primitive)

    def levels_on_gpu(self, options) -> bool:
        """Whether compute shaders make a view's levels (and patch points): at the camera's levels,
        wherever the GPU tessellates whatever a frame's triangles (a hardware device, or method
        ``gpu``); else the CPU makes them (TessellationTable.levels, the reference)."""
        software_auto = options.method == "auto" and self.device.capabilities.is_software
        return options.level is None and not software_auto and self.uses_gpu(options)

    def prepare(self, view, draw_list, rows: np.ndarray, view_projection: np.ndarray, height: int
                ) -> dict[int, TessellatedDraw]:
        """This frame's surface of each tessellated row (by its group) at the
        camera's levels (or the view's fixed level): on the GPU, the control
        values uploaded (compute shaders making the patch points and levels,
        ``levels_on_gpu``) or the CPU's patch points and levels; on the CPU,
        the triangles as a mesh."""
        options = view.tessellation
        on_gpu = self.levels_on_gpu(options)
        surfaces = []
        for row in rows.tolist():
            node = draw_list.nodes[row]
            primitive = draw_list.primitives[draw_list.primitive_of[row]]
            tables = self.tables(primitive)
            model = node.scene.world_matrix(node).astype(np.float64)
            group = int(draw_list.group_of[row])
            if on_gpu:
                patches = self._gpu_patches(node, primitive, tables)
                patches.update_on_gpu(gpu_control_values(node, primitive), model, view_projection, height,
                                      options.pixels_per_segment, options.max_error)
                surfaces.append((group, TessellatedDraw(patches, None, patches.triangles())))
                continue
            values = control_values(node, primitive)
            tessellation = tables.tessellation
            points = tessellation.table.control_points(values)
            levels = tessellation.fixed_levels(options.level) if options.level is not None else \
                tessellation.levels(values, model, view_projection, height, options.pixels_per_segment,
                                    options.max_error, points)
            surfaces.append((group, node, primitive, tables, values, points, levels,
                             int(tessellation.gpu_triangles(levels).sum())))
        if on_gpu:
            return dict(surfaces)
        gpu = self.uses_gpu(options, sum(surface[-1] for surface in surfaces))  # the whole frame one way
        draws = {}
        for group, node, primitive, tables, values, points, levels, triangles in surfaces:
            if gpu:
                patches = self._gpu_patches(node, primitive, tables)
                patches.update(values, levels, points)
                draws[group] = TessellatedDraw(patches, None, triangles)
            else:
                result = tessellate(tables.tessellation, values, levels, points)
                draws[group] = TessellatedDraw(None, _mesh_of(result, tables, primitive), len(result.indices))
        return draws

    def _gpu_patches(self, node, primitive, tables: SurfaceTables) -> TessellatedPatches:
        key = (id(node), id(primitive))
        held = self._patches.get(key)
        if held is None or held[0][0]() is not node or held[0][1]() is not primitive or \
                held[1].tessellation is not tables.tessellation:
            if held is not None:
                held[1].release()
            held = self._patches[key] = ((weakref.ref(node), weakref.ref(primitive)),
                                         TessellatedPatches(self.device, tables.tessellation, tables.texcoords,
                                                            tables.colors))
        return held[1]

    def collect(self) -> None:
        """Let go of what belonged to nodes and primitives that no longer exist."""
        for key in [k for k, (refs, _) in self._patches.items() if refs[0]() is None or refs[1]() is None]:
            self._patches.pop(key)[1].release()

    def release(self) -> None:
        """Free every drawable's GPU patches."""
        for _, patches in self._patches.values():
            patches.release()
        self._patches.clear()


def _mesh_of(result, tables: SurfaceTables, primitive) -> Primitive:
    """The CPU tessellation as a primitive of what the GPU's surface carries,
    each vertex made as the evaluation stage makes it (shaders/subdivision/
    evaluation.glsl): displaced along the limit normal by the material's map,
    the derivatives moved with it (the height's slope from the map's texels
    either side), the normal from them, and a tangent along the texture's s.
    With colours, every triangle's corners are vertices of their own, coloured
    by the triangle's own patch (as the GPU's patches are), so a colour that
    changes from one face to the next changes at their border."""
    positions, normals = result.values[:, :3], result.normals
    attributes = {}
    if tables.texcoords is not None:
        corners = tables.texcoords[result.patches]
        texcoords = _bilinear(corners, result.uv)
        t_u, t_v = _bilinear_derivatives(corners, result.uv)
        d_u, d_v = result.d_u, result.d_v
        moved = displacement(primitive.material, texcoords)
        if moved is not None:
            slope_u, slope_v = _displacement_slopes(primitive.material, texcoords, t_u, t_v)
            positions = positions + normals * moved[:, None]
            d_u, d_v = d_u + normals * slope_u[:, None], d_v + normals * slope_v[:, None]
            normals = unit_normals(d_u, d_v)
        attributes["TEXCOORD_0"] = texcoords.astype(np.float32)
        attributes["TANGENT"] = texture_tangents(t_u, t_v, d_u, d_v, normals).astype(np.float32)
    if "_OCCLUSION" in primitive.attributes:
        attributes["_OCCLUSION"] = result.values[:, 3].astype(np.float32)
    attributes.update(POSITION=positions.astype(np.float32), NORMAL=normals.astype(np.float32))
    indices = result.indices
    if tables.colors is not None:
        corners = indices.reshape(-1)
        attributes = {name: values[corners] for name, values in attributes.items()}
        own = np.repeat(result.triangle_patches, 3)
        attributes["COLOR_0"] = _bilinear(tables.colors[own], result.triangle_uv.reshape(-1, 2)).astype(np.float32)
        indices = np.arange(len(corners), dtype=np.uint32).reshape(-1, 3)
    return Primitive(attributes, indices, material=primitive.material, name=f"{primitive.name}-tessellated")


def texture_tangents(t_u: np.ndarray, t_v: np.ndarray, d_u: np.ndarray, d_v: np.ndarray,
                     normals: np.ndarray) -> np.ndarray:
    """Tangents (N, 4) along the texture's s, as the evaluation stage makes them: [p_s p_t] =
    [p_u p_v] J^-1 for J = d(s, t)/d(u, v) (``t_u``, ``t_v``: the texture coordinates' derivatives),
    w making the bitangent (normal x tangent) w run against t, as glTF's TANGENT.w does (its t runs
    down the image, a normal map's +Y up it); p_u where J is singular."""
    det = t_u[:, 0] * t_v[:, 1] - t_v[:, 0] * t_u[:, 1]
    regular = np.abs(det) >= 1e-20
    inverse = 1.0 / np.where(regular, det, 1.0)[:, None]
    p_s = (d_u * t_v[:, 1:] - d_v * t_u[:, 1:]) * inverse
    p_t = (d_v * t_u[:, :1] - d_u * t_v[:, :1]) * inverse
    direction = np.where(regular[:, None], p_s, d_u)
    direction = direction / np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-300)
    along = regular & (np.einsum("ij,ij->i", np.cross(normals, p_s), p_t) > 0)
    return np.concatenate([direction, np.where(along, -1.0, 1.0)[:, None]], axis=1)


def _bilinear_derivatives(corners: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The derivatives along u and v (N, C each) of ``_bilinear``'s values."""
    u, v = uv[:, :1], uv[:, 1:]
    c0, c1, c2, c3 = corners[:, 0], corners[:, 1], corners[:, 2], corners[:, 3]
    return (1 - v) * (c1 - c0) + v * (c2 - c3), (1 - u) * (c3 - c0) + u * (c2 - c1)


def _displacement_slopes(material, texcoords: np.ndarray, t_u: np.ndarray, t_v: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """How fast the displacement grows along u and v (N each): its slope in texture coordinates from the
    map's texels either side (as the evaluation stage takes it), through the coordinates' derivatives."""
    image = np.asarray(material.textures[DISPLACEMENT_SLOT].texture.image)
    texel = 1.0 / np.array([image.shape[1], image.shape[0]], dtype=np.float64)
    across, down = np.diag(texel)  # one texel along s, one along t
    slope = np.stack([displacement(material, texcoords + across) - displacement(material, texcoords - across),
                      displacement(material, texcoords + down) - displacement(material, texcoords - down)],
                     axis=1) / (2 * texel)
    return np.einsum("ij,ij->i", slope, t_u), np.einsum("ij,ij->i", slope, t_v)


def _bilinear(corners: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Values at ``uv`` (N, 2) inside patches whose four corners hold ``corners`` (N, 4, C),
    counter-clockwise from (0, 0)."""
    u, v = uv[:, :1], uv[:, 1:]
    return (1 - u) * (1 - v) * corners[:, 0] + u * (1 - v) * corners[:, 1] + u * v * corners[:, 2] + \
        (1 - u) * v * corners[:, 3]


def displacement_bound(material) -> float:
    """How far a material's displacement may move its surface (object units); 0 without a map."""
    if material is None or DISPLACEMENT_SLOT not in material.textures:
        return 0.0
    surface = get_surface(material.surface)
    scale = surface.value(material.params, "displacement_scale")
    middle = surface.value(material.params, "displacement_midlevel")
    return abs(scale) * max(middle, 1.0 - middle)


def displacement(material, texcoords: np.ndarray) -> np.ndarray | None:
    """Each vertex's move along its normal by the material's displacement map
    at ``texcoords`` (N, 2), sampled as the GPU's stage does (level 0,
    bilinear, the sampler's wrap, the slot's texture transform); None
    without a map."""
    if material is None or DISPLACEMENT_SLOT not in material.textures:
        return None
    ref = material.textures[DISPLACEMENT_SLOT]
    surface = get_surface(material.surface)
    image = np.asarray(ref.texture.image)
    heights = image[..., 0] if image.ndim == 3 else image
    heights = heights.astype(np.float64) / (255.0 if heights.dtype == np.uint8 else 65535.0
                                            if heights.dtype == np.uint16 else 1.0)
    st = np.c_[texcoords, np.ones(len(texcoords))] @ ref.uv_matrix().astype(np.float64).T
    rows, columns = heights.shape
    sampler = ref.sampler
    if sampler.filter == "nearest":
        value = heights[_wrap(np.floor(st[:, 1] * rows).astype(np.int64), rows, sampler.wrap_t),
                        _wrap(np.floor(st[:, 0] * columns).astype(np.int64), columns, sampler.wrap_s)]
    else:
        x, y = st[:, 0] * columns - 0.5, st[:, 1] * rows - 0.5
        x0, y0 = np.floor(x), np.floor(y)
        fx, fy = x - x0, y - y0
        xs = _wrap(np.stack([x0, x0 + 1], 1).astype(np.int64), columns, sampler.wrap_s)
        ys = _wrap(np.stack([y0, y0 + 1], 1).astype(np.int64), rows, sampler.wrap_t)
        value = ((1 - fy) * ((1 - fx) * heights[ys[:, 0], xs[:, 0]] + fx * heights[ys[:, 0], xs[:, 1]])
                 + fy * ((1 - fx) * heights[ys[:, 1], xs[:, 0]] + fx * heights[ys[:, 1], xs[:, 1]]))
    return surface.value(material.params, "displacement_scale") * (
        value - surface.value(material.params, "displacement_midlevel"))


def _wrap(index: np.ndarray, size: int, mode: str) -> np.ndarray:
    """Texel indices wrapped as a sampler's wrap mode does."""
    if mode == "clamp":
        return np.clip(index, 0, size - 1)
    if mode == "mirror":
        period = index % (2 * size)
        return np.where(period < size, period, 2 * size - 1 - period)
    return index % size
