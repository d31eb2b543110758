"""Catmull-Clark subdivision after OpenSubdiv's Far layer: control-mesh
topology, refinement rules, stencil tables, exact limit masks, and a
feature-adaptive patch table for GPU tessellation. NumPy and SciPy only."""

from .evaluate import LimitTable, StencilEvaluator
from .limit import LimitStencils
from .mesh import ControlMesh, RefinedMesh, refine_uniform, stencil_table
from .patches import PatchTable, build_patch_table
from .topology import INFINITE, TopologyError
from .vertex_limits import limit_stencils, vertex_locations

__all__ = ["ControlMesh", "INFINITE", "LimitStencils", "LimitTable", "PatchTable", "RefinedMesh", "StencilEvaluator",
           "TopologyError", "build_patch_table", "limit_stencils", "refine_uniform", "stencil_table", "vertex_locations"]
