"""A demo as a scene file: the scene, the view that shows it (the scene's
DEMOENGINE_view: its camera by name, background, exposure, layers, the
ambient, shadow and tessellation options, and its post effects with their
options) and its timeline (DEMOENGINE_timeline). ``save_demo`` writes any
demo that plays from a timeline; ``SavedDemo`` plays the file exactly as the
demo that wrote it (docs/scene-format.md describes both extensions)."""

from __future__ import annotations

from pathlib import Path

from ..effects import EFFECTS
from ..errors import ConfigError
from ..params import options_from_json, options_json
from ..render import AmbientOptions, ShadowOptions, View
from ..render.options import TessellationOptions
from ..scene import Timeline
from ..scene.timeline import Stage
from .base import Demo, TimelineDemo

VIEW_EXTENSION = "DEMOENGINE_view"
#: The view's option groups a file keeps, by field name.
VIEW_OPTIONS = {"ambient": AmbientOptions, "shadows": ShadowOptions, "tessellation": TessellationOptions}
#: The view's own declared fields a file keeps.
VIEW_FIELDS = ("background", "exposure", "msaa")


def describe_view(view: View) -> dict:
    """The view as DEMOENGINE_view's JSON: what a file needs to show its scene as ``view`` does."""
    if view.environment is not None:
        raise ConfigError("the view is lit by an environment, which a scene file cannot hold yet",
                          where="DEMOENGINE_view", hint="light it with the ambient hemisphere to save it")
    unnamed = [type(p).__name__ for p in view.post if not getattr(p, "effect", "")]
    if unnamed:
        raise ConfigError(f"post pass {unnamed[0]} has no effect name, so a file cannot say what it is",
                          where="DEMOENGINE_view", hint="known effects: " + ", ".join(EFFECTS))
    fields = options_json(view)
    return {"camera": view.camera.name, "layers": int(view.layers), **{k: fields[k] for k in VIEW_FIELDS},
            **{key: options_json(getattr(view, key)) for key in VIEW_OPTIONS},
            "post": [{"effect": p.effect, "options": options_json(p.options)} for p in view.post]}


def view_from_description(scene, description, device, where: str = VIEW_EXTENSION) -> View:
    """The view DEMOENGINE_view describes, on ``scene``, its post passes made on ``device``."""
    if not isinstance(description, dict):
        raise ConfigError("DEMOENGINE_view is an object", where=where)
    known = {"camera", "layers", "post", *VIEW_FIELDS, *VIEW_OPTIONS}
    unknown = sorted(set(description) - known)
    if unknown:
        raise ConfigError(f"DEMOENGINE_view has no property {unknown[0]!r}", where=where,
                          hint="properties: " + ", ".join(sorted(known)))
    camera = Stage(scene).named("nodes", str(description.get("camera")), f"{where}: camera")
    if camera.camera is None:
        raise ConfigError(f"node {camera.name!r} carries no camera", where=f"{where}: camera")
    post = []
    try:
        for index, entry in enumerate(description.get("post", [])):
            at = f"{where}: post {index}"
            effect = EFFECTS.get(entry.get("effect")) if isinstance(entry, dict) else None
            if effect is None:
                raise ConfigError(f"{entry!r} is not a post effect", where=at, hint="effects: " + ", ".join(EFFECTS))
            post.append(effect(device, options_from_json(effect.options_type, entry.get("options", {}), at)))
        return View(scene, camera, layers=int(description.get("layers", 0xFFFFFFFF)), post=post,
                    **{name: description[name] for name in VIEW_FIELDS if name in description},
                    **{key: options_from_json(cls, description[key], f"{where}: {key}")
                       for key, cls in VIEW_OPTIONS.items() if key in description})
    except Exception:
        for p in post:
            p.release()
        raise


def save_demo(demo: Demo, path: str | Path, *, timeline: Timeline | None = None) -> Path:
    """Write ``demo`` (one that plays from a timeline, or posed as it is now with ``timeline`` given: a
    viewer's recorded edits) as a scene file that ``SavedDemo`` plays the same."""
    from ..io import USD_FORMATS, save
    if Path(path).suffix.lower() in USD_FORMATS:
        raise ConfigError(f"a demo file keeps its view and timeline in glTF extensions, which USD cannot hold, so "
                          f"{Path(path).name} would not replay the {demo.name} demo",
                          hint="save it as .glb or .gltf; `demoengine convert FILE.glb scene.usda` writes its scene")
    timeline = timeline or demo.timeline
    if timeline is None:
        raise ConfigError(f"the {demo.name} demo poses its frames in code, not from a timeline, so a file cannot "
                          "replay it", hint="demos that play from a timeline: toys, dawn, ogre, timemachine")
    scene = demo.scene
    kept = scene.timeline, dict(scene.extensions)
    scene.timeline = timeline
    scene.extensions[VIEW_EXTENSION] = describe_view(demo.view)
    try:
        return save(scene, path)
    finally:
        scene.timeline, scene.extensions = kept


class SavedDemo(TimelineDemo):
    """A demo read from a scene file: its view built from DEMOENGINE_view, its timeline bound to both."""

    def __init__(self, device, asset, where: str = ""):
        self.scene = asset.scene
        self.name = Path(where).stem or "saved"
        description = self.scene.extensions.get(VIEW_EXTENSION)
        if description is None:
            raise ConfigError("the file describes no view (DEMOENGINE_view), so it is a scene, not a demo",
                              where=where or None)
        self.view = view_from_description(self.scene, description, device, f"{where} {VIEW_EXTENSION}".strip())
        self.post = self.view.post
        self.play(self.scene.timeline or Timeline())


def is_saved_demo(asset) -> bool:
    """Whether a file's default scene is a saved demo (it describes its view)."""
    return bool(asset.scenes) and VIEW_EXTENSION in asset.scene.extensions
