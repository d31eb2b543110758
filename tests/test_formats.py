"""The file-format registry (io/formats.py): load, save, convert and the
command line's help all read it, so a format registered by a user is read,
written, converted and listed with no other change."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from demoengine import io
from demoengine.cli import build_parser, main
from demoengine.errors import AssetError, ConfigError
from demoengine.geometry import primitives
from demoengine.io.convert import import_scene
from demoengine.io import formats as registry
from demoengine.io.formats import (FileFormat, describe, file_formats, format_of, register_format, scene_asset,
                                   suffixes)
from demoengine.scene import Material, Mesh, Node, Primitive, Scene

from scenes import mesh_node


def test_the_engines_formats_are_registered_by_suffix():
    names = [f.name for f in file_formats()]
    assert names[:2] == ["glTF 2.0", "USD"] and {"Wavefront OBJ", "FBX", "COLLADA"} <= set(names)
    assert suffixes(readable=True, converted=False) == (".gltf", ".glb", ".usd", ".usda", ".usdc", ".usdz")
    assert suffixes(writable=True) == (".gltf", ".glb", ".usd", ".usda", ".usdc", ".usdz")
    assert format_of("Model.GLB").name == "glTF 2.0"
    assert format_of("chair.OBJ", converting=True).name == "Wavefront OBJ"
    with pytest.raises(AssetError, match="cannot read .obj") as refused:
        format_of("chair.obj")
    assert "demoengine convert chair.obj chair.glb" in refused.value.hint
    with pytest.raises(AssetError, match="cannot write .fbx") as refused:
        format_of("out.fbx", writing=True)
    assert ".usdz" in refused.value.hint
    with pytest.raises(AssetError, match="cannot read files without a suffix"):
        format_of("README")


def test_a_bad_registration_is_refused():
    with pytest.raises(ConfigError, match="already glTF 2.0's"):
        register_format(FileFormat("Other", (".glb",)))
    with pytest.raises(ConfigError, match="lower case with its dot"):
        register_format(FileFormat("Shouting", (".XYZ",)))


def test_usd_has_no_embedded_buffer(tmp_path):
    scene = Scene([mesh_node("box", primitives.box(), Material("pbr"))])
    with pytest.raises(ConfigError, match="USD has no such choice"):
        io.save(scene, tmp_path / "box.usda", embed=True)


def test_a_registered_format_is_read_written_converted_and_listed(tmp_path, capsys, monkeypatch):
    """A toy point-list format: JSON {"points": [[x, y, z], ...]}, read as one point primitive."""
    def read(path, options):
        points = np.asarray(json.loads(Path(path).read_text())["points"], dtype=np.float32)
        node = Node("points", mesh=Mesh([Primitive({"POSITION": points}, mode="points", material=Material("unlit"))]))
        return scene_asset(Scene([node]), str(path), "points test")

    def write(content, path, embed):
        scene = content if isinstance(content, Scene) else content.scene
        points = [p.attributes["POSITION"].tolist() for n in scene.nodes if n.mesh for p in n.mesh.primitives]
        Path(path).write_text(json.dumps({"points": [q for block in points for q in block]}))
        return Path(path)

    monkeypatch.setattr(registry, "_FORMATS", dict(registry._FORMATS))  # the engine's registry as it was, after
    register_format(FileFormat("Point list", (".points",), read, write))
    source = tmp_path / "three.points"
    source.write_text(json.dumps({"points": [[0, 0, 0], [1, 0, 0], [0, 2, 0]]}))
    scene = io.load(source)
    assert scene.nodes[0].mesh.primitives[0].vertex_count == 3
    io.save(scene, tmp_path / "copy.glb")
    np.testing.assert_array_equal(io.load(tmp_path / "copy.glb").nodes[0].mesh.primitives[0]
                                  .attributes["POSITION"], [[0, 0, 0], [1, 0, 0], [0, 2, 0]])
    io.save(import_scene(tmp_path / "copy.glb"), tmp_path / "back.points")
    assert json.loads((tmp_path / "back.points").read_text())["points"][2] == [0, 2, 0]
    assert "Point list (.points)" in describe() and "Point list (.points)" in describe(writing=True)
    helps = build_parser()._subparsers._group_actions[0].choices
    assert "Point list (.points)" in helps["convert"].format_help().replace("\n", " ").replace("  ", " ")
    assert main(["info", str(source)]) == 0
    assert f"{source}: Point list from points test" in capsys.readouterr().out


def test_a_converted_file_over_the_limit_is_refused(tmp_path):
    path = tmp_path / "big.obj"
    path.write_text("v 0 0 0\n" * 100)
    with pytest.raises(AssetError, match="over the limit of 10"):
        format_of(path, converting=True).read(path, io.LoadOptions(max_bytes=10))
