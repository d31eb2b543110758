"""demoengine: a real-time demo engine after the GeForce FX demo suite.

Layers, each using only those below it (docs/architecture.md is the map):
``gpu`` (the thin layer over moderngl, the only importer of it);
``params`` and ``surfaces`` (every parameter and surface shader declared
once, with no GL context); ``geometry`` (procedural meshes, transforms,
Catmull-Clark subdivision: NumPy and SciPy); ``scene`` (the scene graph,
plain data) and ``io`` (glTF 2.0 files and converters); ``render`` (the
renderer: frames, passes, program variants, the post chain); ``effects``
(the demos' techniques as post passes); ``demos`` (complete scenes as
functions of time); and the ``demoengine`` command line.
"""

from .errors import AssetError, ConfigError, DemoEngineError, DeviceError, OutputError, ParameterError, ShaderError

__version__ = "0.1.0"

__all__ = ["AssetError", "ConfigError", "DemoEngineError", "DeviceError", "OutputError", "ParameterError",
           "ShaderError", "__version__"]
