"""Arithmetic baked into textures (Time Machine's lesson, "don't be afraid of
textures"): a function of up to three variables sampled into a 1D, 2D or 3D
table at a stated precision with its largest error measured, and the
faux-BRDF table (a BRDF projected onto (N.L, N.H) with its highlight's
intensity factored out), the highlight's table, and the dynamic bump's
surround maps. Made on the CPU; the renderer uploads what they make."""

from .aging import rust_depth, rust_table, rust_table_params
from .faux_brdf import FauxBRDF, LafortuneModel, faux_brdf, lacquer
from .specular import specular_table
from .surround import bump_normals, surround_map
from .tables import PRECISIONS, BakedTable, bake_table

__all__ = ["BakedTable", "FauxBRDF", "LafortuneModel", "PRECISIONS", "bake_table", "bump_normals", "faux_brdf",
           "lacquer", "rust_depth", "rust_table", "rust_table_params", "specular_table", "surround_map"]
