"""The demos, built from procedural content: ``get_demo(name, device)``."""

from __future__ import annotations

from ..errors import ConfigError
from .base import Demo
from .check import CheckDemo
from .dawn import DawnDemo
from .ogre import OgreDemo
from .timemachine import TimeMachineDemo
from .toys import ToysDemo

#: Demos by command-line name.
DEMOS: dict[str, type[Demo]] = {CheckDemo.name: CheckDemo, ToysDemo.name: ToysDemo, DawnDemo.name: DawnDemo,
                                 OgreDemo.name: OgreDemo, TimeMachineDemo.name: TimeMachineDemo}


def get_demo(name: str, device, options: dict | None = None) -> Demo:
    """Build the demo called ``name`` on ``device`` with ``options`` (names
    of its declared :attr:`Demo.options` to values, checked against them)."""
    demo = DEMOS.get(name)
    if demo is None:
        raise ConfigError(f"no demo called {name!r}", hint="demos: " + ", ".join(DEMOS))
    declared = {p.name: p for p in demo.options}
    checked = {}
    for key, value in (options or {}).items():
        if key not in declared:
            raise ConfigError(f"the {name} demo has no option {key!r}",
                              hint=f"its options: {', '.join(declared) or 'none'}")
        checked[key] = declared[key].check(value, f"the {name} demo's option {key!r}")
    return demo(device, **checked)


def open_demo(source: str, device, options: dict | None = None, *, data: bytes | None = None) -> Demo:
    """A built-in demo by name (with its ``options``), or a scene file by path (or its ``data``, the
    file's bytes, where the path is not at hand: a render farm's worker): a saved demo plays as it
    was saved, any other file as ``render FILE`` shows it (its animation, its camera)."""
    if source in DEMOS:
        return get_demo(source, device, options)
    from ..io import read_asset
    from .saved import SavedDemo, is_saved_demo
    from .scene_file import SceneFileDemo
    if options:
        raise ConfigError("options are for built-in demos; a scene file is as it was saved", where=source)
    asset = read_asset(data if data is not None else source)
    return SavedDemo(device, asset, source) if is_saved_demo(asset) else SceneFileDemo(asset, source)


__all__ = ["DEMOS", "CheckDemo", "DawnDemo", "Demo", "OgreDemo", "TimeMachineDemo", "ToysDemo", "get_demo", "open_demo"]
