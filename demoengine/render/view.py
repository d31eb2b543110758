"""A view: what to draw (a scene), from where (a camera node), into which
part of the target (a viewport), and how (the effect options)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import ConfigError
from ..scene import Environment, Node, Scene
from ..params import check_fields, param_field
from .options import AmbientOptions, ShadowOptions, TessellationOptions


@dataclass
class View:
    """Scene + camera + viewport + options, as Filament splits them.

    ``camera`` is a node carrying a :class:`~demoengine.scene.camera.Camera`;
    ``viewport`` is (x, y, width, height) in pixels from the bottom-left, or
    None for the whole target; ``layers`` selects nodes by their layer mask;
    ``environment`` lights lit surfaces from every direction (image-based
    lighting) in place of ``ambient``; ``tessellation`` says how subdivision
    surfaces are cut into triangles; ``post`` lists the post-processing passes (depth of field, colour
    matrices) in the order they run.
    """

    scene: Scene
    camera: Node
    viewport: tuple[int, int, int, int] | None = None
    layers: int = 0xFFFFFFFF
    shadows: ShadowOptions = field(default_factory=ShadowOptions)
    ambient: AmbientOptions = field(default_factory=AmbientOptions)
    tessellation: TessellationOptions = field(default_factory=TessellationOptions)
    environment: Environment | None = None  # image-based lighting in place of the ambient hemisphere
    background: tuple[float, float, float] = param_field("color3", (0.0, 0.0, 0.0), range=(0.0, 1e6),
                                                         doc="linear RGB behind everything")
    exposure: float = param_field("float", 1.0, range=(0.0, 1e6), doc="scale from scene radiance to display values")
    msaa: int | None = param_field("int", None, range=(0, 16), optional=True, animatable=False,
                                   doc="samples per pixel of the scene pass (None: the renderer's default)")
    time: float = param_field("float", 0.0, unit="s", doc="the frame's time, for effects that animate with it")
    wireframe: bool = param_field("bool", False, animatable=False,
                                  doc="draw the colour pass's triangles as their edges (shadows stay filled)")
    post: list = field(default_factory=list)  # PostPass objects, run in order after the scene pass

    def __post_init__(self):
        if self.camera.camera is None:
            raise ConfigError(f"view camera node {self.camera.name!r} carries no Camera")
        check_fields(self)
