"""bench/shader_counts.py: the instruction and texture counts bench/aging.py prints come from the
driver's compiled program (Mesa's NIR under MESA_GLSL=dump) and change with what the program does."""

from __future__ import annotations

from aging import colour_program, spending, spends  # bench/, on pytest's pythonpath
from shader_counts import driver_counts, nir_counts, source_counts

VERTEX = "#version 410 core\nvoid main() { gl_Position = vec4(0.0); }"


def fragment(body: str) -> str:
    return f"""#version 410 core
uniform sampler2D u_map;
uniform float u_a;
uniform vec2 u_uv;
out vec4 color;
void main() {{ {body} }}"""


def counted_by_the_driver(device, counts) -> bool:
    """Whether the driver's counts are there to check: Mesa prints its compiled programs, so there they
    must come; a driver that prints none must give none (the bench then counts the source)."""
    mesa = "mesa" in device.gl.info["GL_VERSION"].lower() or "mesa" in device.capabilities.vendor.lower()
    assert (counts is not None) == mesa, (device.capabilities.vendor, device.gl.info["GL_VERSION"])
    return mesa


def test_the_driver_counts_follow_the_program(device):
    programs = {"one fetch": {"vertex": VERTEX, "fragment": fragment("color = texture(u_map, u_uv);")},
                "two fetches and arithmetic": {"vertex": VERTEX, "fragment": fragment(
                    "color = texture(u_map, u_uv) * pow(u_a, 3.3) + textureLod(u_map, u_uv * 2.0, 1.0);")}}
    counts = driver_counts(programs)
    if counted_by_the_driver(device, counts):
        assert counts["one fetch"]["texture"] == 1
        assert counts["two fetches and arithmetic"]["texture"] == 2
        assert counts["two fetches and arithmetic"]["alu"] >= counts["one fetch"]["alu"] + 3  # pow, mul, add, scale


def test_nir_and_source_counts_read_what_they_are_given():
    nir = """impl main {
	vec1 32 ssa_0 = load_const (0x40533333 = 3.300000)
	vec1 32 ssa_1 = deref_var &a (uniform float)
	vec4 32 ssa_2 = (float32)tex ssa_1 (texture_deref), ssa_1 (sampler_deref), ssa_0 (coord)
	vec2 32 ssa_3 = (int32)txs ssa_1 (texture_deref), ssa_0 (lod)
	vec1 32 ssa_4 = fpow ssa_0, ssa_0
	vec1 32 ssa_5 = fmul ssa_4, ssa_0
	vec4 32 ssa_6 = vec4 ssa_5, ssa_5, ssa_5, ssa_5
	intrinsic store_deref (ssa_1, ssa_6) (wrmask=xyzw /*15*/, access=0)
}"""
    assert nir_counts(nir) == {"alu": 2, "texture": 1}  # the size query and the moves are not counted
    source = "#define X 1\n// texture(u, v) in a comment\ncolor = texture(u_map, uv) * 2.0 + max(a, b);"
    assert source_counts(source) == {"alu": 3, "texture": 1}


def test_a_renderer_lists_the_programs_it_compiled_and_their_counts_differ_by_permutation(device):
    """ProgramVariants.compiled (through bench/aging.py's colour_program): the colour pass's program of
    a material, with and without a table;
    the driver's counts see the table's one fetch in place of pow()."""
    from demoengine.demos.content import looking_at, mesh_node
    from demoengine.geometry import primitives
    from demoengine.gpu import RenderTarget
    from demoengine.lookup import specular_table
    from demoengine.render import Renderer, View
    from demoengine.scene import Light, Material, Scene, Texture, TextureRef
    from scenes import top_down_camera

    table = TextureRef(Texture(specular_table().stored, colorspace="linear"))
    renderer, target = Renderer(device), RenderTarget(device, (16, 16), color=("rgba8",), depth="depth24")
    sources = {}
    try:
        for label, textures in (("computed", {}), ("table", {"specular_table": table})):
            panel = mesh_node("panel", primitives.plane((2.0, 2.0)), Material("aging_wood", {}, textures))
            sun = looking_at("sun", (1.0, 5.0, 0.0), (0.0, 0.0, 0.0), light=Light("directional"))
            camera = top_down_camera(1.0)
            renderer.render(View(Scene([panel, sun, camera]), camera, msaa=0), target)
            program = colour_program(renderer, panel.mesh.primitives[0].material)
            sources[label] = {stage: source.text for stage, source in program.sources.items()}
    finally:
        target.release()
        renderer.release()
    assert "#define HAS_SPECULAR_TABLE" in sources["table"]["fragment"]
    counts = driver_counts(sources)
    if counted_by_the_driver(device, counts):
        assert counts["table"]["texture"] == counts["computed"]["texture"] + 1


def test_what_a_programs_lighting_spends_is_its_variants_without_each_part(device):
    """bench/aging.py's spending: the wood lit by a shadowed directional light and a plain point light
    compiles as drawn, without its shadow filtering and with the first light alone; without the shadow
    the driver counts fewer instructions and fetches, and spends groups the counts by material and way."""
    from demoengine.demos.content import looking_at, mesh_node
    from demoengine.geometry import primitives
    from demoengine.gpu import RenderTarget
    from demoengine.render import Renderer, View
    from demoengine.scene import Light, Material, Scene
    from scenes import top_down_camera

    renderer, target = Renderer(device), RenderTarget(device, (16, 16), color=("rgba8",), depth="depth24")
    try:
        panel = mesh_node("panel", primitives.plane((2.0, 2.0)), Material("aging_wood", {}))
        sun = looking_at("sun", (1.0, 5.0, 0.0), (0.0, 0.0, 0.0), light=Light("directional", cast_shadows=True))
        lamp = looking_at("lamp", (0.0, 2.0, 1.0), (0.0, 0.0, 0.0), light=Light("point"))
        camera = top_down_camera(1.0)
        renderer.render(View(Scene([panel, sun, lamp, camera]), camera, msaa=0), target)
        ways = spending(renderer, panel.mesh.primitives[0].material)
    finally:
        target.release()
        renderer.release()
    assert set(ways) == {"as drawn", "no shadows", "first light alone"}
    assert "SHADOW_COUNT 1" in ways["as drawn"]["fragment"] and "SHADOW_COUNT 1" not in ways["no shadows"]["fragment"]
    assert "LIGHT_COUNT 2" in ways["as drawn"]["fragment"] and "LIGHT_COUNT 1" in ways["first light alone"]["fragment"]
    counts = driver_counts({f"wood/spends/{way}": texts for way, texts in ways.items()})
    if counted_by_the_driver(device, counts):  # (a loop over the lights counts its body once: static counts)
        found = spends(counts)["wood"]
        assert found["no shadows"]["texture"] < found["as drawn"]["texture"]
        assert found["no shadows"]["alu"] < found["as drawn"]["alu"]
