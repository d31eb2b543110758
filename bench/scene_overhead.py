"""The renderer against bare moderngl loops, in one run, on the same context,
at the sizes users render (1280x720) and at a test size (256x256).

Three scenes, each frame the camera orbiting a little and the pixels read
back into NumPy (what ``render_image`` returns):

* ``sphere``: one UV sphere of about 1M triangles, one draw;
* ``cubes N`` (2,000 and 10,000): cubes of 0.5 m with random rotations and
  a colour each (one Material per cube, the way users write it), scattered
  through a 60 x 16 x 60 m room that the camera stands in, so part of them
  are outside the view.

Everything is lit by one directional light with Blinn-Phong shading and a
sky-and-ground ambient, back faces culled, 45 degree vertical field of
view, written to an sRGB target. The bare loops compute the same lighting
in a shader written for just this (no loops, no permutations) and draw:

* ``bare``: the sphere in one draw; the cubes one draw each, two uniform
  writes per cube (model matrix and colour), no culling;
* ``bare instanced`` (cubes): one instanced draw, model matrices and colours
  as per-instance vertex attributes uploaded every frame.
* the peer (cubes; when ``pip install panda3d`` is there, else "not
  measured"): Panda3D drawing a node per cube, and the same cubes after its
  standard optimisation for static scenes, ``render.flattenStrong()``,
  headless (``p3headlessgl``), its frame copied to RAM; lit by its
  fixed-function (per-vertex) lights, so its pixels are not compared.

The renderer is measured at 1x (no MSAA: the bars), with 4x MSAA, and
with the View's default settings (the renderer's default MSAA: none on a
software rasterizer, 4x on a GPU), each after the frames a still scene
takes to merge (render/merging.py), and at 1x merging nothing (every cube
instanced). Rounds alternate between the loops;
each figure is the median frame time including the readback.

    python bench/scene_overhead.py [--sizes 1280x720 256x256] [--counts 2000 10000] [--repeats 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import moderngl
import numpy as np

from demoengine.geometry import primitives, transforms
from demoengine.gpu import Device
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.render.merging import SETTLE_FRAMES, VERTEX_BUDGET
from demoengine.scene import Camera, Light, Material, Mesh, Node, Primitive, Scene

FOV_Y = math.radians(45.0)
NEAR, FAR = 0.1, 200.0
CUBE = 0.5
ROOM = np.array([60.0, 16.0, 60.0])
SUN_TOWARDS = np.array([0.35, 0.85, 0.4]) / np.linalg.norm([0.35, 0.85, 0.4])
SUN_LUX = 3.0
SKY, GROUND = (0.30, 0.34, 0.42), (0.10, 0.09, 0.08)
SPECULAR, SHININESS = (0.04, 0.04, 0.04), 32.0
ORBIT_STEP = math.radians(0.5)  # per frame
BARS = {"cubes 10000": 0.8, "cubes 2000": 1.0, "sphere": 1.3}

# The same lighting as the blinn_phong surface with one directional light:
# Lambert plus the normalized Blinn-Phong lobe, and the ambient hemisphere.
BARE_VERTEX = """#version 410 core
in vec3 in_position;
in vec3 in_normal;
#ifdef INSTANCED
in mat4 in_model;
in vec4 in_color;
#else
uniform mat4 u_model;
uniform vec4 u_color;
#endif
uniform mat4 u_view_projection;
out vec3 v_world;
out vec3 v_normal;
flat out vec4 v_color;
void main() {
#ifdef INSTANCED
    mat4 model = in_model;
    v_color = in_color;
#else
    mat4 model = u_model;
    v_color = u_color;
#endif
    vec4 world = model * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = mat3(model) * in_normal;  // rotations only
    gl_Position = u_view_projection * world;
}
"""
BARE_FRAGMENT = """#version 410 core
in vec3 v_world;
in vec3 v_normal;
flat in vec4 v_color;
uniform vec3 u_eye;
uniform vec3 u_to_light;
uniform vec3 u_illuminance;
uniform vec3 u_sky;
uniform vec3 u_ground;
uniform vec3 u_specular;
uniform float u_shininess;
layout(location = 0) out vec4 frag_color;
const float PI = 3.14159265358979;
void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(u_eye - v_world);
    vec3 albedo = v_color.rgb;
    vec3 color = albedo * mix(u_ground, u_sky, n.y * 0.5 + 0.5);
    float n_dot_l = dot(n, u_to_light);
    if (n_dot_l > 0.0) {
        vec3 h = normalize(u_to_light + v);
        vec3 brdf = albedo / PI + u_specular * (u_shininess + 8.0) / (8.0 * PI) * pow(max(dot(n, h), 0.0), u_shininess);
        color += brdf * u_illuminance * n_dot_l;
    }
    frag_color = vec4(color, 1.0);
}
"""
_GL_FRAMEBUFFER_SRGB = 0x8DB9
_GL_SRGB8_ALPHA8 = 0x8C43


# -- the scenes -----------------------------------------------------------------------
class SphereScene:
    """One ~1M-triangle sphere the camera circles."""

    name = "sphere"

    def __init__(self):
        self.mesh = primitives.uv_sphere(1.0, 1000, 500)
        self.colors = np.array([[0.8, 0.45, 0.25, 1.0]], np.float32)
        self.models = np.eye(4, dtype=np.float32)[None]

    def eye(self, frame: int) -> np.ndarray:
        angle = frame * ORBIT_STEP
        return np.array([3.2 * math.sin(angle), 0.8, 3.2 * math.cos(angle)])

    target = np.zeros(3)


class CubesScene:
    """``count`` cubes with random rotations and colours, through a room the camera stands in."""

    def __init__(self, count: int):
        self.name = f"cubes {count}"
        rng = np.random.default_rng(count)
        self.mesh = primitives.box((CUBE, CUBE, CUBE))
        positions = (rng.random((count, 3)) - 0.5) * ROOM
        axes = rng.normal(size=(count, 3))
        angles = rng.uniform(0, 2 * math.pi, count)
        self.models = np.stack([transforms.translation(p) @ transforms.rotation(a, t)
                                for p, a, t in zip(positions, axes, angles)]).astype(np.float32)
        self.colors = np.concatenate([rng.uniform(0.15, 0.95, (count, 3)), np.ones((count, 1))], 1).astype(np.float32)

    def eye(self, frame: int) -> np.ndarray:
        angle = frame * ORBIT_STEP
        return np.array([12.0 * math.sin(angle), 3.0, 12.0 * math.cos(angle)])

    target = np.zeros(3)


def view_projection(scene, frame: int, size) -> np.ndarray:
    view = transforms.look_at(scene.eye(frame), scene.target)
    return transforms.perspective(FOV_Y, size[0] / size[1], NEAR, FAR) @ view


# -- the renderer -----------------------------------------------------------------------
class EngineLoop:
    """The scene as scene-graph nodes, drawn by ``Renderer.render_image`` (``merge_budget`` 0: nothing
    merged, every cube instanced)."""

    def __init__(self, device, scene, msaa, merge_budget: int = VERTEX_BUDGET):
        self.renderer = Renderer(device, merge_budget=merge_budget)
        self.scene = scene
        graph = Scene()
        attributes = {"POSITION": scene.mesh.positions, "NORMAL": scene.mesh.normals}
        for i, (model, color) in enumerate(zip(scene.models, scene.colors)):
            material = Material("blinn_phong", {"diffuse": tuple(map(float, color[:3])), "specular": SPECULAR,
                                                "shininess": SHININESS})
            graph.add(Node(f"object {i}", matrix=model, mesh=Mesh([Primitive(attributes, scene.mesh.indices,
                                                                             material=material)])))
        sun = transforms.look_at(SUN_TOWARDS * 10, (0, 0, 0), (0, 0, 1) if abs(SUN_TOWARDS[1]) > 0.99 else (0, 1, 0))
        graph.add(Node("sun", matrix=np.linalg.inv(sun), light=Light("directional", intensity=SUN_LUX)))
        self.camera = graph.add(Node("camera", camera=Camera(fov_y=FOV_Y, near=NEAR, far=FAR)))
        options = {} if msaa is None else {"msaa": msaa}
        self.view = View(graph, self.camera, ambient=AmbientOptions(SKY, GROUND), **options)
        self.stats = None

    def frame(self, frame: int, size) -> np.ndarray:
        self.camera.matrix = np.linalg.inv(transforms.look_at(self.scene.eye(frame), self.scene.target))
        image = self.renderer.render_image(self.view, size)
        self.stats = self.renderer.last_stats
        return image

    def release(self):
        self.renderer.release()


# -- the bare loops ------------------------------------------------------------------------
class BareLoop:
    """moderngl alone on the same context: per-object uniforms, or one instanced draw."""

    def __init__(self, device, scene, size, instanced: bool):
        ctx = self.ctx = device.gl
        self.device, self.scene, self.size, self.instanced = device, scene, size, instanced
        defines = "#define INSTANCED\n" if instanced else ""
        self.program = ctx.program(vertex_shader=BARE_VERTEX.replace("#version 410 core\n", "#version 410 core\n" + defines),
                                   fragment_shader=BARE_FRAGMENT)
        p = self.program
        p["u_to_light"].value = tuple(map(float, SUN_TOWARDS))
        p["u_illuminance"].value = (SUN_LUX,) * 3
        p["u_sky"].value, p["u_ground"].value = SKY, GROUND
        p["u_specular"].value, p["u_shininess"].value = SPECULAR, SHININESS
        mesh = scene.mesh
        self.buffers = [ctx.buffer(mesh.positions.tobytes()), ctx.buffer(mesh.normals.tobytes()),
                        ctx.buffer(mesh.indices.tobytes())]
        content = [(self.buffers[0], "3f", "in_position"), (self.buffers[1], "3f", "in_normal")]
        if instanced:
            self.instances = ctx.buffer(reserve=len(scene.models) * 80, dynamic=True)
            content.append((self.instances, "16f 4f/i", "in_model", "in_color"))
            self.buffers.append(self.instances)
        self.vao = ctx.vertex_array(p, content, self.buffers[2], index_element_size=4)
        self.color = ctx.texture(size, 4, internal_format=_GL_SRGB8_ALPHA8)
        self.depth = ctx.depth_renderbuffer(size)
        self.fbo = ctx.framebuffer([self.color], self.depth)
        self.models = [np.ascontiguousarray(m.T).tobytes() for m in scene.models]
        self.colors = [c.tobytes() for c in scene.colors]

    def frame(self, frame: int, size) -> np.ndarray:
        ctx, p = self.ctx, self.program
        self.fbo.use()
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.enable_direct(_GL_FRAMEBUFFER_SRGB)
        self.fbo.clear(0.0, 0.0, 0.0, 1.0)
        p["u_view_projection"].write(np.ascontiguousarray(view_projection(self.scene, frame, size).T, np.float32))
        p["u_eye"].value = tuple(map(float, self.scene.eye(frame)))
        if self.instanced:
            data = np.concatenate([self.scene.models.transpose(0, 2, 1).reshape(-1, 16), self.scene.colors], 1)
            self.instances.write(np.ascontiguousarray(data, np.float32))
            self.vao.render(instances=len(self.scene.models))
        else:
            u_model, u_color, render = p["u_model"], p["u_color"], self.vao.render
            for model, color in zip(self.models, self.colors):
                u_model.write(model)
                u_color.write(color)
                render()
        pixels = np.frombuffer(self.fbo.read(components=4), np.uint8).reshape(size[1], size[0], 4)
        ctx.disable_direct(_GL_FRAMEBUFFER_SRGB)
        return pixels[::-1]

    def release(self):
        self.ctx.detect_framebuffer(0).use()  # never delete the bound framebuffer
        for obj in (self.vao, *self.buffers, self.fbo, self.color, self.depth, self.program):
            obj.release()
        self.device.state.reset()  # the loop changed GL state behind the cache


# -- the peer -------------------------------------------------------------------------------
def panda3d_available() -> bool:
    """Whether Panda3D is installed (``pip install panda3d``): its loops are measured, else "not measured"."""
    import importlib.util
    return importlib.util.find_spec("panda3d") is not None


#: The bare loops' lighting as a Panda3D GLSL program, for its flattened cubes (vertices in world space).
PANDA_VERTEX = """#version 330
uniform mat4 p3d_ModelViewProjectionMatrix;
uniform mat4 p3d_ModelMatrix;
in vec4 p3d_Vertex;
in vec3 p3d_Normal;
in vec4 p3d_Color;
out vec3 v_world;
out vec3 v_normal;
flat out vec4 v_color;
void main() {
    v_world = (p3d_ModelMatrix * p3d_Vertex).xyz;
    v_normal = mat3(p3d_ModelMatrix) * p3d_Normal;
    v_color = p3d_Color;
    gl_Position = p3d_ModelViewProjectionMatrix * p3d_Vertex;
}
"""


class PandaLoop:
    """Panda3D drawing the cubes as its users would: a node per cube (its colour set on the node), or the
    same static cubes merged by ``render.flattenStrong()`` (colours baked into vertices, a few geoms), lit
    by one directional light and an ambient one (fixed-function, per vertex: its shader generator asks for
    Cg, which this build cannot compile here) or, ``per_pixel``, by the bare loops' fragment program (the
    engine's lighting, so that the frames cost the same shading), headless
    (``p3headlessgl``, an offscreen buffer), its window texture copied to RAM every frame. One ShowBase a
    process: the variants are scene graphs of their own under it, drawn in turn by one display region."""

    _base = None

    def __init__(self, device, scene, size, flatten: bool, per_pixel: bool = False):
        from panda3d.core import (AmbientLight, DirectionalLight, GeomNode, GraphicsOutput, LMatrix4f, NodePath,
                                  PerspectiveLens, Point3, Shader, Texture, Vec3, loadPrcFileData)
        self.device, self.scene, self.size = device, scene, size
        if PandaLoop._base is None:
            loadPrcFileData("", f"load-display p3headlessgl\nwindow-type offscreen\nwin-size {size[0]} {size[1]}\n"
                                "audio-library-name null\nframebuffer-srgb true\nsync-video false\n")
            from direct.showbase.ShowBase import ShowBase
            PandaLoop._base = ShowBase()
        base = self.base = PandaLoop._base
        self.root = NodePath("cubes")
        geom = _panda_box(scene.mesh)
        for i, (model, color) in enumerate(zip(scene.models, scene.colors)):
            holder = self.root.attachNewNode(GeomNode(f"cube {i}"))
            holder.node().addGeom(geom)
            holder.setMat(LMatrix4f(*np.ascontiguousarray(model.T, np.float64).reshape(-1)))
            holder.setColor(*map(float, color))
        sun = self.root.attachNewNode(DirectionalLight("sun"))
        sun.node().setColor((SUN_LUX / math.pi,) * 3 + (1.0,))
        sun.lookAt(Point3(*map(float, -SUN_TOWARDS)), Vec3(0.0, 1.0, 0.0))
        ambient = self.root.attachNewNode(AmbientLight("sky"))
        ambient.node().setColor(tuple((np.add(SKY, GROUND) / 2).tolist()) + (1.0,))
        self.root.setLight(sun)
        self.root.setLight(ambient)
        if flatten:
            self.root.flattenStrong()
        self.per_pixel = per_pixel
        if per_pixel:
            self.root.setShader(Shader.make(Shader.SL_GLSL, PANDA_VERTEX,
                                            BARE_FRAGMENT.replace("#version 410 core", "#version 330")))
            for name, value in (("u_to_light", tuple(map(float, SUN_TOWARDS))), ("u_illuminance", (SUN_LUX,) * 3),
                                ("u_sky", SKY), ("u_ground", GROUND), ("u_specular", SPECULAR),
                                ("u_shininess", SHININESS)):
                self.root.setShaderInput(name, value)
        self.geoms = sum(n.node().getNumGeoms() for n in self.root.findAllMatches("**/+GeomNode"))
        lens = PerspectiveLens()
        lens.setFov(math.degrees(2 * math.atan(math.tan(FOV_Y / 2) * size[0] / size[1])), math.degrees(FOV_Y))
        lens.setNearFar(NEAR, FAR)
        base.cam.node().setLens(lens)
        self.texture = Texture("frame")
        base.win.addRenderTexture(self.texture, GraphicsOutput.RTMCopyRam)
        base.win.setClearColor((0.0, 0.0, 0.0, 1.0))
        device.make_current()  # making Panda's window made its context current

    def frame(self, frame: int, size) -> np.ndarray:
        from panda3d.core import Point3, Vec3
        base = self.base
        self.root.reparentTo(base.render)
        eye, target = self.scene.eye(frame), self.scene.target
        base.cam.setPos(*map(float, eye))
        base.cam.lookAt(Point3(*map(float, target)), Vec3(0.0, 1.0, 0.0))  # this scene is +Y up, Panda's +Z
        if self.per_pixel:
            self.root.setShaderInput("u_eye", tuple(map(float, eye)))
        base.graphicsEngine.renderFrame()
        pixels = np.frombuffer(bytes(self.texture.getRamImageAs("RGBA")), np.uint8)
        self.root.detachNode()
        self.device.make_current()  # Panda's context was current for its frame
        return pixels.reshape(self.texture.getYSize(), self.texture.getXSize(), 4)[::-1]

    def release(self):
        self.base.win.clearRenderTextures()
        self.root.removeNode()
        self.device.make_current()


def _panda_box(mesh):
    """The cube as one Panda3D Geom of positions and normals."""
    from panda3d.core import Geom, GeomTriangles, GeomVertexData, GeomVertexFormat, GeomVertexWriter
    data = GeomVertexData("box", GeomVertexFormat.getV3n3(), Geom.UHStatic)
    data.setNumRows(len(mesh.positions))
    positions, normals = GeomVertexWriter(data, "vertex"), GeomVertexWriter(data, "normal")
    for p, n in zip(mesh.positions.tolist(), mesh.normals.tolist()):
        positions.addData3(*p)
        normals.addData3(*n)
    triangles = GeomTriangles(Geom.UHStatic)
    for a, b, c in mesh.indices.reshape(-1, 3).tolist():
        triangles.addVertices(a, b, c)
    geom = Geom(data)
    geom.addPrimitive(triangles)
    return geom


# -- measuring ------------------------------------------------------------------------------
def measure(device, scene, size, repeats: int) -> dict:
    loops = {"engine 1x": EngineLoop(device, scene, 0), "engine 4x": EngineLoop(device, scene, 4),
             "engine default": EngineLoop(device, scene, None),
             "engine unmerged": EngineLoop(device, scene, 0, merge_budget=0),
             "bare": BareLoop(device, scene, size, instanced=False)}
    if len(scene.models) > 1:
        loops["bare instanced"] = BareLoop(device, scene, size, instanced=True)
        if panda3d_available():
            loops["panda3d nodes"] = PandaLoop(device, scene, size, flatten=False)
            loops["panda3d flattened"] = PandaLoop(device, scene, size, flatten=True)
            loops["panda3d flattened per pixel"] = PandaLoop(device, scene, size, flatten=True, per_pixel=True)
    times = {name: [] for name in loops}
    images = {}
    for name, loop in loops.items():  # warm up: uploads, compiles; the still cubes settle and merge
        for _ in range(SETTLE_FRAMES + 1 if isinstance(loop, EngineLoop) else 1):
            images[name] = loop.frame(0, size)
        if isinstance(loop, BareLoop):
            device.state.reset()
    for round_ in range(repeats):
        for name, loop in loops.items():
            device.finish()
            start = time.perf_counter()
            loop.frame(round_ + 1, size)
            times[name].append(time.perf_counter() - start)
            if isinstance(loop, BareLoop):
                device.state.reset()
    row = {"scene": scene.name, "size": f"{size[0]}x{size[1]}"}
    for name, samples in times.items():
        row[name.replace(" ", "_") + "_ms"] = statistics.median(samples) * 1e3
    for name in loops:
        key = name.replace(" ", "_")
        if name != "bare":
            row[key + "_ratio"] = row[key + "_ms"] / row["bare_ms"]
        if name != "engine 1x":  # the engine's frame over each other loop's (issue 31's bars read two)
            row["engine_1x_over_" + key] = row["engine_1x_ms"] / row[key + "_ms"]
    # The same work on both sides: the images agree but for a few edge pixels.
    difference = np.abs(images["engine 1x"].astype(int) - images["bare"].astype(int)).max(axis=2)
    row["pixels_differing_by_over_2"] = float(np.mean(difference > 2))
    if "panda3d flattened" in loops:
        row["panda3d_flattened_geoms"] = loops["panda3d flattened"].geoms
        difference = np.abs(images["panda3d flattened per pixel"].astype(int) - images["bare"].astype(int)).max(axis=2)
        row["panda3d_per_pixel_pixels_differing_by_over_2"] = float(np.mean(difference > 2))
    stats = loops["engine 1x"].stats
    if stats is not None:
        row.update(draws=stats.draws, instances=stats.instances, culled=stats.culled, objects=stats.objects,
                   merged=stats.merged, unmerged_draws=loops["engine unmerged"].stats.draws)
    difference = np.abs(images["engine 1x"].astype(int) - images["engine unmerged"].astype(int)).max(axis=2)
    row["merged_pixels_differing_by_over_2"] = float(np.mean(difference > 2))
    for loop in loops.values():
        loop.release()
    return row


def parse_size(text: str) -> tuple[int, int]:
    width, height = text.lower().split("x")
    return int(width), int(height)


def run(sizes, counts, repeats) -> dict:
    device = Device.headless()
    rows = []
    for size in sizes:
        for scene in [SphereScene()] + [CubesScene(n) for n in counts]:
            rows.append(measure(device, scene, size, repeats))
    name = device.capabilities.renderer
    device.release()
    return {"renderer": name, "repeats": repeats, "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", nargs="+", default=["1280x720", "256x256"])
    parser.add_argument("--counts", type=int, nargs="+", default=[2000, 10000])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    result = run([parse_size(s) for s in args.sizes], args.counts, args.repeats)
    print(f"scene overhead: frame ms including readback, median of {result['repeats']}, {result['renderer']}")
    print(f"{'':22} {'--------------- ms ---------------':>45} {'--------- / bare ---------':>28}")
    print(f"{'scene':>12} {'size':>9} {'engine 1x':>10} {'4x':>7} {'default':>8} {'bare':>7} {'instanced':>10} "
          f"{'1x':>6} {'4x':>6} {'default':>8} {'inst.':>6} {'draws':>6} {'culled':>7} {'diff':>6}")
    nan = float("nan")
    for r in result["rows"]:
        print(f"{r['scene']:>12} {r['size']:>9} {r['engine_1x_ms']:10.1f} {r['engine_4x_ms']:7.1f} "
              f"{r['engine_default_ms']:8.1f} {r['bare_ms']:7.1f} {r.get('bare_instanced_ms', nan):10.1f} "
              f"{r['engine_1x_ratio']:6.2f} {r['engine_4x_ratio']:6.2f} {r['engine_default_ratio']:8.2f} "
              f"{r.get('bare_instanced_ratio', nan):6.2f} {r.get('draws', -1):>6} "
              f"{r.get('culled', -1):>7} {r['pixels_differing_by_over_2']:6.3f}")
    for r in result["rows"]:
        bar = BARS.get(r["scene"])
        if bar is not None and r["size"] == "1280x720":
            verdict = "met" if r["engine_1x_ratio"] <= bar else "NOT met"
            print(f"bar: {r['scene']} at 1280x720, 1x, at most {bar}x bare -> {verdict} ({r['engine_1x_ratio']:.2f})")
    print("static batching and the peer, the same cubes in the same run (issue 31's bars: engine 1x at most "
          "1.0x Panda3D's flattenStrong and 0.8x the bare instanced loop):")
    for r in result["rows"]:
        if r["scene"] == "sphere":
            continue
        instanced = r["engine_1x_over_bare_instanced"]
        print(f"{r['scene']:>12} {r['size']:>9}   merged {r['merged']} of {r['objects']} into {r['draws']} draws "
              f"(unmerged {r['unmerged_draws']}): {r['engine_1x_ms']:.1f} ms vs unmerged {r['engine_unmerged_ms']:.1f} "
              f"({r['engine_1x_over_engine_unmerged']:.2f}x, pixels differing by over 2: "
              f"{r['merged_pixels_differing_by_over_2']:.4f}); over bare instanced {instanced:.2f} "
              f"({'met' if instanced <= 0.8 else 'not met'})")
        if "panda3d_nodes_ms" not in r:
            print(f"{'':23}Panda3D: not measured (pip install panda3d)")
            continue
        flattened = r["engine_1x_over_panda3d_flattened"]
        print(f"{'':23}Panda3D a node a cube {r['panda3d_nodes_ms']:7.1f} ms, flattenStrong "
              f"{r['panda3d_flattened_ms']:6.1f} ms ({r['panda3d_flattened_geoms']} geoms); engine 1x over them "
              f"{r['engine_1x_over_panda3d_nodes']:.2f} and {flattened:.2f} "
              f"({'met' if flattened <= 1.0 else 'not met'})")
        print(f"{'':23}Panda3D flattenStrong lit per pixel as the engine is (the bare loops' program; pixels "
              f"differing from the bare loop's by over 2: {r['panda3d_per_pixel_pixels_differing_by_over_2']:.4f}) "
              f"{r['panda3d_flattened_per_pixel_ms']:6.1f} ms; engine 1x over it "
              f"{r['engine_1x_over_panda3d_flattened_per_pixel']:.2f}")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
