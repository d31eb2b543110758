"""Loading USD against loading glTF of the same content, in one run (median
of several loads each): a 1,000,000-triangle mesh (bench/gltf_load.py's
grid, written as .glb and as .usdc by the engine's writers), and a
100-joint skinned character built with the USD API (a tube of rings along a
chain of joints, two influences a point, two seconds of animation at 24
time codes a second), read from .usdc and from the .glb the engine converts
it to. Beside each, the USD library's own floor: opening the stage and
reading the mesh's points, face counts and indices (or computing the skin's
influences) with nothing built. And the character's load split in two: the
time spent checking its animation channels (samplers and the properties'
declarations) and the rest, the reading.

    python bench/usd_load.py [--triangles 1000000] [--joints 100] [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from demoengine import io
from gltf_load import write_grid
from timing import median_ms


def write_character(path: Path, joints: int, ring: int = 16) -> int:
    """A tube along a chain of ``joints`` joints (a ring of ``ring`` points at each), skinned two joints a
    point, bending over 48 time codes. Returns its triangle count."""
    from pxr import Gf, Usd, UsdGeom, UsdSkel
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(24)
    root = UsdSkel.Root.Define(stage, "/character")
    skeleton = UsdSkel.Skeleton.Define(stage, "/character/skeleton")
    names = ["/".join(f"j{k}" for k in range(j + 1)) for j in range(joints)]
    skeleton.CreateJointsAttr(names)
    step = 0.1
    skeleton.CreateBindTransformsAttr([Gf.Matrix4d(1.0).SetTranslate(Gf.Vec3d(0, step * j, 0)) for j in range(joints)])
    skeleton.CreateRestTransformsAttr([Gf.Matrix4d(1.0).SetTranslate(Gf.Vec3d(0, step if j else 0, 0))
                                       for j in range(joints)])
    angles = 2 * np.pi * np.arange(ring) / ring
    points = [(0.05 * np.cos(a), step * j, 0.05 * np.sin(a)) for j in range(joints) for a in angles]
    faces = [[r * ring + k, r * ring + (k + 1) % ring, (r + 1) * ring + (k + 1) % ring, (r + 1) * ring + k]
             for r in range(joints - 1) for k in range(ring)]
    mesh = UsdGeom.Mesh.Define(stage, "/character/tube")
    mesh.CreatePointsAttr(points)
    mesh.CreateFaceVertexCountsAttr([4] * len(faces))
    mesh.CreateFaceVertexIndicesAttr([i for f in faces for i in f])
    mesh.CreateSubdivisionSchemeAttr("none")
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
    binding.CreateJointIndicesPrimvar(False, 2).Set([j for j in range(joints) for _ in range(ring)
                                                     for j in (j, min(j + 1, joints - 1))])
    binding.CreateJointWeightsPrimvar(False, 2).Set([0.7, 0.3] * joints * ring)
    animation = UsdSkel.Animation.Define(stage, "/character/skeleton/bend")
    animation.CreateJointsAttr(names)
    animation.CreateTranslationsAttr().Set([Gf.Vec3f(0, step if j else 0, 0) for j in range(joints)], 0)
    animation.CreateScalesAttr().Set([Gf.Vec3h(1, 1, 1)] * joints, 0)
    for code in range(0, 49, 4):
        turn = Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1), 0.5 * np.sin(code / 8)).GetQuat())
        animation.CreateRotationsAttr().Set([turn] * joints, code)
    UsdSkel.BindingAPI.Apply(skeleton.GetPrim()).CreateAnimationSourceRel().SetTargets([animation.GetPath()])
    stage.GetRootLayer().Save()
    del root
    return 2 * len(faces)


def library_floor_mesh(path: Path) -> None:
    """USD alone: open the stage and read every mesh's points, counts and indices into arrays."""
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.Open(str(path))
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh):
            mesh = UsdGeom.Mesh(prim)
            np.array(mesh.GetPointsAttr().Get()), np.array(mesh.GetFaceVertexCountsAttr().Get())
            np.array(mesh.GetFaceVertexIndicesAttr().Get())


def library_floor_skin(path: Path) -> None:
    """USD alone: open the stage, populate UsdSkel's cache, compute every skinned mesh's influences and the
    skeleton's joint transforms at every time sample."""
    from pxr import Usd, UsdGeom, UsdSkel
    stage = Usd.Stage.Open(str(path))
    cache = UsdSkel.Cache()
    for prim in stage.Traverse():
        if prim.IsA(UsdSkel.Root):
            cache.Populate(UsdSkel.Root(prim), Usd.PrimDefaultPredicate)
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh):
            query = cache.GetSkinningQuery(prim)
            query.ComputeVaryingJointInfluences(len(UsdGeom.Mesh(prim).GetPointsAttr().Get()))
        if prim.IsA(UsdSkel.Skeleton):
            skel = cache.GetSkelQuery(UsdSkel.Skeleton(prim))
            for t in skel.GetAnimQuery().GetJointTransformTimeSamples():
                skel.ComputeJointLocalTransforms(t)


@contextlib.contextmanager
def timed_checks(spent: list):
    """Add to ``spent[0]`` the seconds inside the animation's checked constructors (AnimationSampler's and
    Channel's, one at a time or many at once), outermost calls only."""
    from demoengine.scene.animation import AnimationSampler, Channel
    depth = [0]
    originals = {(cls, name): cls.__dict__[name] for cls in (AnimationSampler, Channel)
                 for name in ("__init__", "many")}

    def timed(function):
        def run(*args, **kwargs):
            depth[0] += 1
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                depth[0] -= 1
                if depth[0] == 0:
                    spent[0] += time.perf_counter() - start
        return run
    for (cls, name), original in originals.items():
        wrapped = classmethod(timed(original.__func__)) if isinstance(original, classmethod) else timed(original)
        setattr(cls, name, wrapped)
    try:
        yield
    finally:
        for (cls, name), original in originals.items():
            setattr(cls, name, original)


def check_split(path: Path, repeats: int) -> dict:
    """The median load of ``path`` and, of that load, the median time checking channels."""
    totals, checks = [], []
    io.load(path)
    for _ in range(repeats):
        spent = [0.0]
        with timed_checks(spent):
            start = time.perf_counter()
            io.load(path)
            totals.append((time.perf_counter() - start) * 1e3)
        checks.append(spent[0] * 1e3)
    total, checking = statistics.median(totals), statistics.median(checks)
    return {"checking_ms": round(checking, 2), "reading_ms": round(total - checking, 2),
            "checking_over_reading": round(checking / (total - checking), 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triangles", type=int, default=1_000_000)
    parser.add_argument("--joints", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    figures = {}
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        triangles = write_grid(folder / "grid.glb", args.triangles)
        io.save(io.load(folder / "grid.glb"), folder / "grid.usdc")
        write_character(folder / "character.usdc", args.joints)
        io.save(io.load(folder / "character.usdc"), folder / "character.glb")
        for name, floor in (("grid", library_floor_mesh), ("character", library_floor_skin)):
            usd = median_ms(lambda: io.load(folder / f"{name}.usdc"), args.repeats)
            gltf = median_ms(lambda: io.load(folder / f"{name}.glb"), args.repeats)
            library = median_ms(lambda: floor(folder / f"{name}.usdc"), args.repeats)
            figures[name] = {"usd_ms": round(usd, 2), "gltf_ms": round(gltf, 2), "usd_library_ms": round(library, 2),
                             "usd_over_gltf": round(usd / gltf, 3), "usd_over_library": round(usd / library, 3)}
        figures["character"].update(check_split(folder / "character.usdc", args.repeats))
    figures["grid"]["triangles"], figures["character"]["joints"] = triangles, args.joints
    print(f"loading USD (.usdc) against glTF (.glb) of the same content, median of {args.repeats}")
    for name, row in figures.items():
        what = f"{row['triangles']:,} triangles" if name == "grid" else f"{row['joints']} joints, skinned, animated"
        print(f"  {name} ({what}): USD {row['usd_ms']:.1f} ms, glTF {row['gltf_ms']:.1f} ms "
              f"({row['usd_over_gltf']:.2f}x); the USD library alone {row['usd_library_ms']:.1f} ms "
              f"(the engine's USD load {row['usd_over_library']:.2f}x that)")
    split = figures["character"]
    print(f"  the character's USD load: reading {split['reading_ms']:.1f} ms, checking its channels "
          f"{split['checking_ms']:.1f} ms ({split['checking_over_reading']:.2f}x the reading; bar: at most 1x)")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
