"""bench/frame_cpu.py: a case's frames really run in a child under Mesa's no-op driver (which draws
nothing), report the renderer's stages and counts, and the scenes it builds are the sizes it says."""

from __future__ import annotations

from frame_cpu import case_demo, run_child  # bench/, on pytest's pythonpath


def test_a_case_runs_in_a_child_under_the_no_op_driver():
    figures = run_child("check", (64, 64), 2, noop=True)
    assert figures["renderer"] == "NOOP"
    assert figures["frame_ms"] > 0 and figures["draws"] > 0 and figures["program_binds"] > 0
    assert figures["uploaded_bytes"] > 0
    assert {"culling", "scene"} <= set(figures["stages_ms"])


def test_the_scenes_are_a_thousand_nodes_and_a_character_of_100_joints_and_50_targets(device):
    nodes = case_demo("nodes", device)
    assert sum(n.mesh is not None for n in nodes.scene.nodes) == 1000
    character = case_demo("character", device)
    skinned = next(n for n in character.scene.nodes if n.skin is not None)
    assert len(skinned.skin.joints) == 100 and len(skinned.mesh.primitives[0].targets) == 50
