"""The GLSL types that reflection reports, by their GL enum.

Each entry gives the GLSL spelling, the scalar kind and the NumPy shape of one
element as the engine's API takes it. Matrices are given as (rows, columns)
arrays used with column vectors, as everywhere in the engine; the upload
transposes them to GL's column-major order.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GLType:
    """A GLSL type: its name, scalar kind ('float', 'int', 'uint', 'bool',
    'double', 'sampler') and the NumPy shape of one element."""

    glsl: str
    kind: str
    shape: tuple[int, ...]

    @property
    def is_matrix(self) -> bool:
        """Whether values need transposing to GL's column-major order."""
        return len(self.shape) == 2

    @property
    def components(self) -> int:
        """Scalars in one element."""
        count = 1
        for n in self.shape:
            count *= n
        return count


def _table() -> dict[int, GLType]:
    t: dict[int, GLType] = {
        0x1406: GLType("float", "float", ()),
        0x8B50: GLType("vec2", "float", (2,)),
        0x8B51: GLType("vec3", "float", (3,)),
        0x8B52: GLType("vec4", "float", (4,)),
        0x140A: GLType("double", "double", ()),
        0x8FFC: GLType("dvec2", "double", (2,)),
        0x8FFD: GLType("dvec3", "double", (3,)),
        0x8FFE: GLType("dvec4", "double", (4,)),
        0x1404: GLType("int", "int", ()),
        0x8B53: GLType("ivec2", "int", (2,)),
        0x8B54: GLType("ivec3", "int", (3,)),
        0x8B55: GLType("ivec4", "int", (4,)),
        0x1405: GLType("uint", "uint", ()),
        0x8DC6: GLType("uvec2", "uint", (2,)),
        0x8DC7: GLType("uvec3", "uint", (3,)),
        0x8DC8: GLType("uvec4", "uint", (4,)),
        0x8B56: GLType("bool", "bool", ()),
        0x8B57: GLType("bvec2", "bool", (2,)),
        0x8B58: GLType("bvec3", "bool", (3,)),
        0x8B59: GLType("bvec4", "bool", (4,)),
        # matCxR has C columns and R rows: shape (R, C).
        0x8B5A: GLType("mat2", "float", (2, 2)),
        0x8B5B: GLType("mat3", "float", (3, 3)),
        0x8B5C: GLType("mat4", "float", (4, 4)),
        0x8B65: GLType("mat2x3", "float", (3, 2)),
        0x8B66: GLType("mat2x4", "float", (4, 2)),
        0x8B67: GLType("mat3x2", "float", (2, 3)),
        0x8B68: GLType("mat3x4", "float", (4, 3)),
        0x8B69: GLType("mat4x2", "float", (2, 4)),
        0x8B6A: GLType("mat4x3", "float", (3, 4)),
    }
    samplers = {
        0x8B5D: "sampler1D", 0x8B5E: "sampler2D", 0x8B5F: "sampler3D", 0x8B60: "samplerCube",
        0x8B61: "sampler1DShadow", 0x8B62: "sampler2DShadow", 0x8DC0: "sampler1DArray",
        0x8DC1: "sampler2DArray", 0x8DC2: "samplerBuffer", 0x8DC3: "sampler1DArrayShadow",
        0x8DC4: "sampler2DArrayShadow", 0x8DC5: "samplerCubeShadow", 0x900C: "samplerCubeArray",
        0x900D: "samplerCubeArrayShadow", 0x9108: "sampler2DMS", 0x910B: "sampler2DMSArray",
        0x8DCA: "isampler2D", 0x8DCB: "isampler3D", 0x8DCC: "isamplerCube", 0x8DCF: "isampler2DArray",
        0x8DD2: "usampler2D", 0x8DD3: "usampler3D", 0x8DD4: "usamplerCube", 0x8DD7: "usampler2DArray",
        0x8B63: "sampler2DRect", 0x8B64: "sampler2DRectShadow",
    }
    for enum, name in samplers.items():
        t[enum] = GLType(name, "sampler", ())
    return t


GL_TYPES = _table()


def gl_type(enum: int) -> GLType:
    """Look up a GL type enum; unknown ones (images, atomic counters) are
    reported as opaque so that reflection never fails on them."""
    return GL_TYPES.get(enum, GLType(f"opaque(0x{enum:04X})", "opaque", ()))
