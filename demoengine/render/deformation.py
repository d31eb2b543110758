"""The frame's deformation on the GPU: every skinned node's joints in one
texture (a linear skin's matrices as their top three rows, a dual-quaternion
skin's rigid parts and stretches: :func:`joint_texels`), and each deformed
group's ``Deform`` block (its active morph targets as (target, weight)
pairs, where its skin's joints start),
packed once a frame into one buffer; and the vertex-feature axes a group's
program variants take from its deformers. The vertex stage that reads
them is ``shaders/render/deform.glsl``."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..gpu import Buffer, Device, Texture2D
from ..geometry.deform import dual_quaternion_parts
from ..scene.pose import joint_matrices, morph_weights
from .blocks import pack_aligned
from .frame import Deformation
from .resources import GpuResources, morph_attributes
from .uniforms import pack_deform
from .variants import JOINT_TEXELS_PER_ROW

#: Morph weights this small are left out of a draw's active targets.
MORPH_WEIGHT_EPSILON = 1e-6


class DeformationUploads:
    """The deform buffer and the joint texture of one renderer, written by :meth:`prepare` each frame
    and bound per group by :meth:`bind`."""

    def __init__(self, device: Device, resources: GpuResources, alignment: int, binding: int):
        self.device, self.resources = device, resources
        self._alignment, self._binding = alignment, binding
        self._deform = Buffer(device, size=4096, dynamic=True, label="deform")
        self._joints: Texture2D | None = None

    def prepare(self, draw_list) -> Deformation | None:
        """This frame's joint matrices and every deformed group's Deform block, uploaded (None: nothing
        in the draw list is deformed on the GPU)."""
        groups = [g for g in draw_list.groups if g.deformer is not None and not g.tessellated]
        if not groups:
            return None
        skinned = list({id(g.deformer): g.deformer for g in groups if g.deformer.skin is not None}.values())
        first_texel, texels, start = {}, [], 0
        for node in skinned:
            first_texel[id(node)] = start
            texels.append(joint_texels(joint_matrices(node), node.skin.method))
            start += len(texels[-1])
        joints = self._joint_texture(np.concatenate(texels)) if texels else None
        blocks = []
        for group in groups:
            node, primitive = group.deformer, group.primitive
            pairs = np.zeros((0, 2), dtype=np.float32)
            if primitive.targets:  # the targets' texture now, so a file beyond the device is refused first
                self.resources.morph_targets(primitive, node)
                weights = morph_weights(node, primitive)
                active = np.flatnonzero(np.abs(weights) > MORPH_WEIGHT_EPSILON)
                pairs = np.stack([active, weights[active]], axis=1)
            blocks.append(pack_deform(pairs, first_texel.get(id(node), 0), even(len(primitive.targets))))
        offsets, payload = pack_aligned(blocks, self._alignment)
        self._deform.orphan(max(len(payload), self._deform.size))
        self._deform.write(payload)
        return Deformation({group.index: (int(offset), len(block))
                            for group, offset, block in zip(groups, offsets, blocks)}, joints)

    def bind(self, deformation: Deformation, group, program) -> None:
        """A deformed group's Deform block, morph target texture and the frame's joints."""
        offset, size = deformation.blocks[group.index]
        self._deform.bind_to_uniform_block(self._binding, offset, size)
        if group.primitive.targets and program.has("u_morph_targets"):
            program.bind_texture("u_morph_targets", self.resources.morph_targets(group.primitive))
        if deformation.joints is not None and program.has("u_joints"):
            program.bind_texture("u_joints", deformation.joints)

    def _joint_texture(self, rows: np.ndarray) -> Texture2D:
        """The frame's joint texels (T, 4) as RGBA32F, JOINT_TEXELS_PER_ROW texels a row (the layout
        render/deform.glsl reads): its whole rows, then the last row's texels in use, uploaded (not the
        rest of that row: 100 joints are 300 of its 3,072 texels)."""
        height = -(-len(rows) // JOINT_TEXELS_PER_ROW)
        if self._joints is None or self._joints.size != (JOINT_TEXELS_PER_ROW, height):
            if self._joints is not None:
                self._joints.release()
            self._joints = Texture2D(self.device, (JOINT_TEXELS_PER_ROW, height), "rgba32f", label="joints")
        rows = np.ascontiguousarray(rows, dtype=np.float32)
        whole = (height - 1) * JOINT_TEXELS_PER_ROW
        if whole:
            self._joints.write_region(rows[:whole].reshape(height - 1, JOINT_TEXELS_PER_ROW, 4))
        self._joints.write_region(rows[whole:][None], 0, height - 1)
        return self._joints

    def release(self) -> None:
        """Free the deform buffer and the joint texture."""
        self._deform.release()
        if self._joints is not None:
            self._joints.release()
            self._joints = None


def joint_texels(matrices: np.ndarray, method: str) -> np.ndarray:
    """A skin's joint matrices (J, 4, 4) as the texels (T, 4) render/deform.glsl reads: linear, each
    matrix's top three rows (three texels a joint); dual quaternion, four a joint: the unit dual
    quaternion's real and dual parts (x, y, z, w), then its symmetric stretch's six entries (P00, P01,
    P02, P11) and (P12, P22, 0, 0)."""
    matrices = np.asarray(matrices, np.float64)
    if method == "linear":
        return matrices[:, :3, :].reshape(-1, 4).astype(np.float32)
    real, dual, stretch = dual_quaternion_parts(matrices)
    upper = stretch[:, [0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]]
    packed = np.concatenate([real, dual, upper, np.zeros((len(matrices), 2))], axis=1)
    return packed.reshape(-1, 4).astype(np.float32)


def even(count: int) -> int:
    """``count`` rounded up to even: the Deform block holds morph targets in (target, weight) pairs of two."""
    return count + count % 2


def deform_axes(group) -> dict:
    """The vertex-feature axes of a group's variants: its morph targets (held
    in an even count of Deform block slots) and what they move, and its
    skin's influences per vertex and its method."""
    node, primitive = group.deformer, group.primitive
    if node is None:
        return {}
    axes = {}
    if primitive.targets:
        axes.update(morph_targets=even(len(primitive.targets)), morph_attributes=morph_attributes(primitive))
    if node.skin is not None:
        names = primitive.attributes
        if "JOINTS_0" not in names or "WEIGHTS_0" not in names:
            raise ConfigError(f"node {node.name!r} has a skin, but primitive {primitive.name!r} has no JOINTS_0 "
                              "and WEIGHTS_0", hint="give the primitive its joints and weights, or the node no skin")
        axes["skin_influences"] = 8 if "JOINTS_1" in names and "WEIGHTS_1" in names else 4
        axes["skin_method"] = node.skin.method
    return axes
