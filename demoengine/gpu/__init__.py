"""The thin GPU layer over moderngl: the only package that imports moderngl.

Everything above speaks this small API and its own vocabulary (vertex
formats, blend modes, topologies, texture formats by name): a
:class:`Device`, buffers and textures made from NumPy arrays, render
targets, programs built from GLSL files with ``#include`` and ``#define``
permutations, immutable pipeline state applied through a cache, full-screen
passes and GPU timers.
"""

from .buffers import TOPOLOGIES, Buffer, VertexArray, VertexBinding, VertexFormat, vertex_data
from .device import MIN_GL_VERSION, Capabilities, Device
from .formats import FORMATS, TextureFormat, texture_format
from .fullscreen import FULLSCREEN_STATE, FullscreenPass
from .program import AttributeInfo, Program, ProgramCache, ProgramKey, UniformBlockInfo, UniformInfo
from .shader_source import ExpandedSource, ShaderLibrary, register_generated_source
from .state import BLEND_MODES, PipelineState, StateCache
from .target import RenderTarget
from .textures import CUBE_FACES, Sampler, SamplerState, Texture2D, Texture3D, TextureArray, TextureCube
from .timer import GpuTimers

__all__ = [
    "AttributeInfo", "BLEND_MODES", "Buffer", "CUBE_FACES", "Capabilities", "Device", "ExpandedSource",
    "FORMATS", "FULLSCREEN_STATE", "FullscreenPass", "GpuTimers", "MIN_GL_VERSION", "PipelineState",
    "Program", "ProgramCache", "ProgramKey", "RenderTarget", "Sampler", "SamplerState", "ShaderLibrary",
    "StateCache", "TOPOLOGIES", "Texture2D", "Texture3D", "TextureArray", "TextureCube", "TextureFormat",
    "UniformBlockInfo", "UniformInfo", "VertexArray", "VertexBinding", "VertexFormat", "register_generated_source",
    "texture_format",
    "vertex_data",
]
