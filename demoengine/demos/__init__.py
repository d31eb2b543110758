"""The demos, built from procedural content: ``get_demo(name, device)``."""

from __future__ import annotations

from pathlib import Path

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


def open_demo(source: str, device, options: dict | None = None, *, data: bytes | None = None,
              looks: dict | None = None) -> Demo:
    """A built-in demo by name (with its ``options``), or a scene file by path (or its ``data``, the
    file's bytes, where the path is not at hand: a render farm's worker): a saved demo plays as it
    was saved, any other file as ``render FILE`` shows it (its animation, its camera, and ``looks``:
    SceneFileDemo's animation, camera, background, exposure and environment; and how it is loaded:
    ``allow_outside``, ``purpose``, io.LoadOptions')."""
    looks = {name: value for name, value in (looks or {}).items() if value is not None}
    from ..io import LoadOptions, read_asset
    load = LoadOptions(allow_outside=bool(looks.pop("allow_outside", False)), purpose=looks.pop("purpose", "render"))
    from .saved import SavedDemo, is_saved_demo
    from .scene_file import SceneFileDemo
    if source not in DEMOS and data is None and not Path(source).exists() and not Path(source).suffix:
        raise ConfigError(f"no demo or scene file called {source!r}", hint="demos: " + ", ".join(DEMOS))
    asset = None if source in DEMOS else read_asset(data if data is not None else source, load)
    saved = asset is not None and is_saved_demo(asset)
    if looks and (asset is None or saved):
        raise ConfigError(f"--{next(iter(looks))} is for scene files; the {source} demo sets its own")
    if asset is None:
        return get_demo(source, device, options)
    if options:
        raise ConfigError("--option is for built-in demos; " + ("a saved demo is as it was saved" if saved else
                                                                "a scene file has none"), where=source)
    return SavedDemo(device, asset, source) if saved else SceneFileDemo(asset, source, **looks)


__all__ = ["DEMOS", "CheckDemo", "DawnDemo", "Demo", "OgreDemo", "TimeMachineDemo", "ToysDemo", "get_demo", "open_demo"]
