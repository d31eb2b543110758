"""demoengine: a real-time demo engine after the GeForce FX demo suite.

Layers, each using only those below it: ``gpu`` (the thin layer over
moderngl), ``geometry`` (procedural meshes and transforms, NumPy only),
``demos`` (complete scenes), and the ``demoengine`` command line.
"""

from .errors import AssetError, ConfigError, DemoEngineError, DeviceError, OutputError, ParameterError, ShaderError

__version__ = "0.1.0"

__all__ = ["AssetError", "ConfigError", "DemoEngineError", "DeviceError", "OutputError", "ParameterError",
           "ShaderError", "__version__"]
