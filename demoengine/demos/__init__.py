"""The demos, built from procedural content: ``get_demo(name, device)``."""

from __future__ import annotations

from ..errors import ConfigError
from .base import Demo
from .check import CheckDemo
from .toys import ToysDemo

#: Demos by command-line name.
DEMOS: dict[str, type[Demo]] = {CheckDemo.name: CheckDemo, ToysDemo.name: ToysDemo}


def get_demo(name: str, device) -> Demo:
    """Build the demo called ``name`` on ``device``."""
    demo = DEMOS.get(name)
    if demo is None:
        raise ConfigError(f"no demo called {name!r}", hint="demos: " + ", ".join(DEMOS))
    return demo(device)


__all__ = ["DEMOS", "CheckDemo", "Demo", "ToysDemo", "get_demo"]
