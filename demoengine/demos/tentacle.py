"""A procedural character that exercises the whole deformation path: a
tapering tentacle skinned to a chain of joints (1 to 8 influences a
vertex) with bulging morph targets, and one looping animation, "swim",
that curls the chain and slides a window of active targets along it (as
Dawn's face had a handful of its 50 blendshapes active at a time).

Its sizes are parameters, so the same content serves the README's
pictures, the tests (small) and bench/deform.py (50,000 vertices, 100
joints, 50 targets). Run as a module to write it as a glTF file:

    python -m demoengine.demos.tentacle tentacle.glb
"""

from __future__ import annotations

import math
import sys

import numpy as np

from ..errors import ConfigError
from ..geometry import primitives, transforms
from ..scene import Animation, AnimationSampler, Channel, Material, Mesh, Node, Primitive, Scene, Skin

HEIGHT = 2.0  # metres, base to tip
RADIUS = 0.22  # at the base


def tentacle(*, rings: int = 64, segments: int = 32, joints: int = 12, influences: int = 4, targets: int = 8,
             active: int = 3, seconds: float = 4.0, keys_per_second: float = 24.0) -> Scene:
    """The tentacle's scene: its joint chain (root "joint 0" at the origin,
    +y up), the skinned node "tentacle", and the animation "swim" of
    ``seconds`` (loops seamlessly), sampled at ``keys_per_second``. About
    ``active`` of the ``targets`` morph targets have non-zero weight at any
    time. ``rings`` x ``segments`` sets the vertex count (about
    (rings + 6) * (segments + 1))."""
    if rings < 2 or segments < 3 or joints < 1 or not 1 <= influences <= 8 or targets < 0:
        raise ConfigError(f"tentacle(rings={rings}, segments={segments}, joints={joints}, "
                          f"influences={influences}, targets={targets}) is not a shape",
                          hint="rings >= 2, segments >= 3, joints >= 1, 1 <= influences <= 8, targets >= 0")
    if (targets and not 0 < active <= targets) or seconds <= 0 or keys_per_second <= 0:
        raise ConfigError(f"active={active}, seconds={seconds}, keys_per_second={keys_per_second} must be "
                          f"positive, with active at most targets ({targets})")
    mesh = _body(rings, segments)
    chain = _chain(joints)
    attributes = {"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords}
    attributes.update(_influences(mesh.positions[:, 1], joints, influences))
    material = Material("pbr", {"base_color": (0.85, 0.35, 0.25, 1.0), "roughness": 0.45}, name="skin")
    primitive = Primitive(attributes, mesh.indices, targets=_bulges(mesh, targets), material=material,
                          name="tentacle")
    length = HEIGHT / joints
    binds = np.stack([transforms.translation((0.0, -j * length, 0.0)) for j in range(joints)]).astype(np.float32)
    body = Node("tentacle", mesh=Mesh([primitive], weights=np.zeros(targets, np.float32)),
                skin=Skin(chain, binds, skeleton=chain[0], name="chain"))
    scene = Scene([chain[0], body], name="tentacle")
    scene.animations.append(_swim(chain, body, targets, active, seconds, keys_per_second))
    return scene


def _radius(v: np.ndarray) -> np.ndarray:
    return RADIUS * (1.0 - 0.8 * v)


def _body(rings: int, segments: int) -> primitives.MeshData:
    """A closed, tapering tube about +y from 0 to HEIGHT with a round tip."""
    v = np.linspace(0.0, 1.0, rings)
    tip = _radius(np.ones(1))[0]
    cap = np.linspace(0.0, math.pi / 2, 6)[1:]
    profile = [(0.0, 0.0), (RADIUS, 0.0)] + list(zip(_radius(v), v * HEIGHT)) \
        + [(tip * math.cos(a), HEIGHT + tip * math.sin(a)) for a in cap]
    return primitives.lathe(profile, segments)


def _chain(count: int) -> list[Node]:
    """Joints along +y, each the child of the one below, one segment apart."""
    chain = [Node("joint 0")]
    for j in range(1, count):
        chain.append(chain[-1].add(Node(f"joint {j}", translation=(0.0, HEIGHT / count, 0.0))))
    return chain


def _influences(heights: np.ndarray, joints: int, influences: int) -> dict:
    """JOINTS_0/WEIGHTS_0 (and _1 past four): each vertex's nearest segment
    centres, weighted by a Gaussian of the distance and normalized."""
    length = HEIGHT / joints
    centres = (np.arange(joints) + 0.5) * length
    distance = np.abs(np.clip(heights, 0.0, HEIGHT)[:, None] - centres[None])
    count = min(influences, joints)
    nearest = np.argsort(distance, axis=1, kind="stable")[:, :count]
    weights = np.exp(-(np.take_along_axis(distance, nearest, axis=1) / length) ** 2)
    weights /= weights.sum(axis=1, keepdims=True)
    sets = 2 if influences > 4 else 1
    padded_joints = np.zeros((len(heights), 4 * sets), np.uint16)
    padded_weights = np.zeros((len(heights), 4 * sets), np.float32)
    padded_joints[:, :count], padded_weights[:, :count] = nearest, weights
    out = {"JOINTS_0": padded_joints[:, :4], "WEIGHTS_0": padded_weights[:, :4]}
    if sets == 2:
        out.update(JOINTS_1=padded_joints[:, 4:], WEIGHTS_1=padded_weights[:, 4:])
    return out


def _bulges(mesh: primitives.MeshData, count: int) -> list[dict]:
    """Morph targets: target i swells the tube around one height into
    1 to 4 lobes, moving each vertex along its radial direction; NORMAL
    deltas from the displaced surface's analytic normal."""
    x, y, z = mesh.positions.T.astype(np.float64)
    theta = np.arctan2(x, z)
    v = np.clip(y / HEIGHT, 0.0, 1.0)
    radius = _radius(v)
    on_tube = (y > 0.0) & (y < HEIGHT) & (np.hypot(x, z) > 1e-6)
    width = 0.08 * HEIGHT
    around = np.stack([np.sin(theta), np.zeros_like(theta), np.cos(theta)], -1)
    tangent_around = np.stack([np.cos(theta), np.zeros_like(theta), -np.sin(theta)], -1)
    flat = np.zeros_like(theta)
    rest = _tube_normal(around, tangent_around, radius, flat, flat, flat)
    out = []
    for i in range(count):
        centre = HEIGHT * (0.15 + 0.7 * ((i * 0.618034) % 1.0))
        lobes, phase = 1 + i % 4, 2.4 * i
        amplitude = RADIUS * 0.45 * (1.0 if i % 3 else -0.6)
        fall = np.exp(-((y - centre) / width) ** 2) * on_tube
        wave = np.cos(lobes * theta + phase)
        d = amplitude * fall * wave
        d_theta = -amplitude * fall * lobes * np.sin(lobes * theta + phase)
        d_y = amplitude * fall * wave * (-2.0 * (y - centre) / width ** 2)
        normal = _tube_normal(around, tangent_around, radius, d, d_theta, d_y)
        out.append({"POSITION": (around * d[:, None]).astype(np.float32),
                    "NORMAL": np.where(on_tube[:, None], normal - rest, 0.0).astype(np.float32)})
    return out


def _tube_normal(around, tangent_around, radius, d, d_theta, d_y) -> np.ndarray:
    """The unit normal of p(theta, y) = (radius(y) + d) * around(theta) + y * up,
    given around(theta) and its derivative."""
    slope = -0.8 * RADIUS / HEIGHT
    p_theta = (radius + d)[:, None] * tangent_around + d_theta[:, None] * around
    p_y = (slope + d_y)[:, None] * around + np.array([0.0, 1.0, 0.0])
    n = np.cross(p_theta, p_y)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def _swim(chain: list[Node], body: Node, targets: int, active: int, seconds: float,
          keys_per_second: float) -> Animation:
    """The chain curls in two travelling waves; a window of ``active``
    targets swells and fades along the morph list. Both loop in ``seconds``."""
    keys = max(2, round(seconds * keys_per_second) + 1)
    times = np.linspace(0.0, seconds, keys)
    phase = 2 * math.pi * times / seconds
    share = 12 / len(chain)  # the same curl along the height, whatever the joint count
    bend = 0.25 * share
    channels = []
    for j, joint in enumerate(chain):
        along = j * share  # the twelfth of the height this joint is at
        rotations = [transforms.quaternion_multiply(
            transforms.quaternion_from_axis_angle((0, 0, 1), bend * math.sin(p - 0.5 * along)),
            transforms.quaternion_from_axis_angle((1, 0, 0), 0.6 * bend * math.cos(2 * p - 0.3 * along)))
            for p in phase]
        channels.append(Channel(AnimationSampler(times, np.array(rotations)), joint, "rotation"))
    if targets:
        slide = (times[:, None] / seconds * targets - np.arange(targets)[None]) % targets
        weights = np.where(slide < active, np.sin(math.pi * slide / active), 0.0)
        channels.append(Channel(AnimationSampler(times, weights), body, "weights"))
    return Animation(channels, name="swim")


def main(argv: list[str] | None = None) -> int:
    """Write the tentacle (default sizes) to the glTF file named on the command line."""
    from ..io import save
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m demoengine.demos.tentacle OUT.glb|OUT.gltf", file=sys.stderr)
        return 2
    print(f"wrote {save(tentacle(), argv[0])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
