"""The engine's exception hierarchy.

Every error the engine raises for bad input or a missing capability is a
:class:`DemoEngineError`. Its message says *what* went wrong, *where* (a file
and line, a JSON pointer, a parameter name) and, when there is one, *what to
do* about it, so that a user never has to read a traceback from deep inside
NumPy or the GL driver.
"""

from __future__ import annotations


class DemoEngineError(Exception):
    """Root of every error the engine raises on purpose.

    Parameters
    ----------
    what:
        One sentence saying what went wrong.
    where:
        The place it went wrong: a path with a line, a JSON pointer, a
        parameter name. Shown before the message.
    hint:
        What the user can do about it. Shown on its own line.
    """

    def __init__(self, what: str, *, where: str | None = None, hint: str | None = None):
        self.what = what
        self.where = where
        self.hint = hint
        super().__init__(self._format())

    def _format(self) -> str:
        text = f"{self.where}: {self.what}" if self.where else self.what
        if self.hint:
            text += f"\n  hint: {self.hint}"
        return text


class DeviceError(DemoEngineError):
    """No usable OpenGL context: a missing library, a driver that is too old."""


class AllocationError(DeviceError):
    """The device could not allocate what was asked (a render target too large for its memory)."""


class ShaderError(DemoEngineError):
    """A shader could not be found, preprocessed, compiled or linked.

    ``diagnostics`` lists every compiler message mapped back to the original
    file and line; ``file`` and ``line`` are those of the first one.
    """

    def __init__(self, what: str, *, where: str | None = None, hint: str | None = None,
                 diagnostics: tuple = ()):
        self.diagnostics = tuple(diagnostics)
        first = self.diagnostics[0] if self.diagnostics else None
        self.file = first.file if first else None
        self.line = first.line if first else None
        super().__init__(what, where=where, hint=hint)


class ParameterError(ShaderError):
    """A shader parameter was set by a name the program lacks, or with a value of
    the wrong type or shape."""


class AssetError(DemoEngineError):
    """A scene file, image or other asset is missing or malformed.

    ``pointer`` is the JSON pointer of the problem inside a glTF document
    (``/accessors/3/count``), when there is one; ``where`` then holds the file
    and the pointer."""

    def __init__(self, what: str, *, where: str | None = None, hint: str | None = None,
                 pointer: str | None = None):
        self.pointer = pointer
        super().__init__(what, where=where, hint=hint)


class ConfigError(DemoEngineError):
    """An option or argument is out of range or inconsistent (an absurd image
    size, an unknown blend mode, a pipeline state field with a bad value)."""


class OutputError(DemoEngineError):
    """A result could not be written (unwritable folder, full disk)."""
