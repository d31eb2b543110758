"""Depth of field: the Toys demo's techniques and the reference they approximate.

Every technique turns the camera's lens (focal length, f-number, distance
in focus) into a circle of confusion per pixel, as a fraction of the image
height. The thin lens gives its diameter on the sensor,
``A f |z - P| / (z (P - f))``; the depth buffer's value is linear in 1/z, so
the CoC is linear in the stored depth: ``coc = |depth * scale + bias|``
(docs/depth-of-field.md derives scale and bias).

- ``simple``: the demo's one fetch from the colour's mip chain, the level
  picked by ``textureGrad`` with the CoC as the derivative.
- ``multisample``: several smaller fetches over the CoC (a 4/5-tap rotated
  grid, or up to 16 Poisson taps turned per pixel), hiding the bilinear
  magnification of coarse levels.
- ``layered``: the scene drawn again in three depth slices (in front of the
  focus zone, in it, behind it), each blurred with the simple technique and
  composited back to front, so blur in front spreads over what is behind
  and sharp pixels do not bleed into blurry ones.
- ``ground_truth``: the accumulation buffer: the scene drawn from K points
  on the aperture, the frustum sheared to keep the focus plane fixed,
  averaged. Slow and exact for a thin lens: the reference.
- ``gather``: scatter-as-gather with a near field (2010s consoles): per-tile
  largest CoC, then a disc of taps where each tap spreads by its own CoC.

``layered`` and ``ground_truth`` draw the scene again, so they must be the
first HDR pass of a view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigError
from ..geometry import transforms
from ..gpu import FULLSCREEN_STATE, FullscreenPass, RenderTarget, Sampler, Texture2D
from ..params import check_fields, param_field
from ..render.post import PostContext, PostPass

TECHNIQUES = ("simple", "multisample", "layered", "ground_truth", "gather")
PATTERNS = ("rotated_grid", "jittered")
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
TILE = 16  # pixels per side of the gather technique's tiles


@dataclass
class DepthOfFieldOptions:
    """Which technique and its settings; the lens itself is the view's camera
    (``focal_length``, ``f_number``, ``focus_distance``), so a rack focus
    animates the camera."""

    technique: str = param_field("enum", "simple", choices=TECHNIQUES, animatable=False)
    max_coc: float = param_field("float", 0.05, range=(0.0, 0.25),
                                 doc="largest CoC diameter, a fraction of the image height")
    samples: int = param_field("int", 8, range=(1, 16), doc="multisample: taps per pixel (4 or 5 for the rotated grid)")
    pattern: str = param_field("enum", "jittered", choices=PATTERNS, animatable=False, doc="multisample: tap pattern")
    layer_coc: float = param_field("float", 0.004, range=(1e-5, 0.25),
                                   doc="layered: the CoC (fraction of the image height) where the focus layer ends")
    lens_samples: int = param_field("int", 64, range=(1, 4096), doc="ground truth: points on the aperture")
    gather_samples: int = param_field("int", 64, range=(1, 128), doc="gather: taps per pixel")
    show_coc: bool = param_field("bool", False,
                                 doc="write the CoC (r: |coc|, g: signed, b: depth value) instead of the image")

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ConfigError when a field is outside its declaration."""
        check_fields(self)


def thin_lens_coc(camera, z):
    """The thin lens's circle of confusion (diameter on the sensor, metres)
    for points ``z`` metres in front of the camera: ``A f |z - P| / (z (P - f))``."""
    z = np.asarray(z, dtype=np.float64)
    focus, focal = camera.focus_distance, camera.focal_length
    _check_focus(focus, focal)
    return camera.aperture * focal * np.abs(z - focus) / (z * (focus - focal))


def coc_scale_bias(camera, near: float, far: float | None) -> tuple[float, float]:
    """Scale and bias with ``|depth * scale + bias|`` = the thin-lens CoC (metres
    on the sensor) for a depth-buffer value in [0, 1] of a perspective
    projection from ``near`` to ``far`` (None: infinitely far)."""
    focus, focal, aperture = camera.focus_distance, camera.focal_length, camera.aperture
    _check_focus(focus, focal)
    span = 1.0 if far is None or math.isinf(far) else (far - near) / far
    scale = aperture * focal * focus * span / ((focus - focal) * near)
    bias = aperture * focal * (near - focus) / ((focus - focal) * near)
    return scale, bias


def focus_zone(camera, coc: float) -> tuple[float, float]:
    """The distances between which the thin-lens CoC stays below ``coc``
    (a fraction of the image height); the far end is inf when the CoC of
    infinitely distant points is smaller."""
    focus = camera.focus_distance
    _check_focus(focus, camera.focal_length)
    limit = camera.aperture * camera.focal_length / ((focus - camera.focal_length) * camera.sensor_height)
    ratio = coc / limit
    return focus / (1.0 + ratio), (focus / (1.0 - ratio) if ratio < 1.0 else math.inf)


def lens_offsets(camera, count: int) -> np.ndarray:
    """``count`` points (camera-space x, y in metres) spread evenly over the
    disc a pinhole must sweep to reproduce the thin lens: radius
    ``A / 2 * P / (P - f)``, on a Vogel spiral (equal area per point)."""
    focus, focal = camera.focus_distance, camera.focal_length
    _check_focus(focus, focal)
    radius = 0.5 * camera.aperture * focus / (focus - focal)
    i = np.arange(count, dtype=np.float64)
    r = radius * np.sqrt((i + 0.5) / count)
    angle = i * GOLDEN_ANGLE
    return np.stack([r * np.cos(angle), r * np.sin(angle)], axis=1)


def sheared_projection(camera, aspect: float, offset) -> np.ndarray:
    """The off-axis projection for an eye moved by ``offset`` (camera-space
    x, y) that keeps the window on the focus plane where the camera sees it."""
    focus, near = camera.focus_distance, camera.near
    far = camera.far if camera.far is not None else 1e6 * near
    half_h = focus * math.tan(camera.fov_y / 2.0)
    half_w = half_h * (camera.aspect or aspect)
    k = near / focus
    return transforms.frustum((-half_w - offset[0]) * k, (half_w - offset[0]) * k,
                              (-half_h - offset[1]) * k, (half_h - offset[1]) * k, near, far)


def _check_focus(focus: float, focal: float) -> None:
    if focus <= focal:
        raise ConfigError(f"camera focus distance {focus} m is not beyond its focal length {focal} m",
                          hint="a thin lens cannot focus nearer than its focal length; "
                               "raise focus_distance or widen fov_y")


class DepthOfField(PostPass):
    """Depth of field as an HDR-stage post pass; ``options`` may change
    between frames (technique included)."""

    stage = "hdr"
    effect = "depth_of_field"
    options_type = DepthOfFieldOptions

    def __init__(self, device, options: DepthOfFieldOptions | None = None):
        self.device = device
        self.options = options or DepthOfFieldOptions()
        self._mipmapped = Sampler(device, filter="linear", mipmap="linear", wrap="clamp")
        self._point = Sampler(device, filter="nearest", mipmap=None, wrap="clamp")
        self._passes: dict[tuple, FullscreenPass] = {}

    # -- the pass --------------------------------------------------------------------
    def apply(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        """Blur ``source`` (the frame's HDR colour) by its depth into ``destination``."""
        options = self.options
        options.validate()
        camera = context.view.camera.camera
        if camera.projection != "perspective":
            raise ConfigError("depth of field needs a perspective camera", where=f"camera {camera.name!r}")
        if options.show_coc:
            self._simple(context, source, destination, show_coc=True)
            return
        technique = options.technique
        if technique in ("layered", "ground_truth") and source is not context.hdr.color_textures[0]:
            raise ConfigError(f"depth of field {technique!r} draws the scene again, so it must be the view's "
                              "first HDR post pass")
        getattr(self, "_" + technique)(context, source, destination)

    def release(self) -> None:
        """Free the pass's programs' vertex arrays and samplers (its targets are the renderer's pool's)."""
        for p in self._passes.values():
            p.release()
        self._passes.clear()
        self._mipmapped.release()
        self._point.release()

    # -- techniques ------------------------------------------------------------------
    def _simple(self, context: PostContext, source: Texture2D, destination: RenderTarget, *,
                show_coc: bool = False) -> None:
        source.build_mipmaps()
        program = self._pass("dof/simple.frag.glsl", SHOW_COC=show_coc)
        program.draw(destination, textures=self._textures(context.hdr, source),
                     params=self._coc_params(context, context.near, context.far), skip_missing=True)

    def _multisample(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        source.build_mipmaps()
        params = self._coc_params(context, context.near, context.far)
        params.update(u_samples=int(self.options.samples), u_rotated_grid=int(self.options.pattern == "rotated_grid"))
        self._pass("dof/multisample.frag.glsl").draw(destination, textures=self._textures(context.hdr, source),
                                                      params=params)

    def _layered(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        camera = context.view.camera.camera
        near, far = context.near, context.far
        front, back = focus_zone(camera, self.options.layer_coc)
        front = min(max(front, near), far)
        back = min(max(back, front), far)
        cuts = [near, front, back, far]
        layers = [(a, b) for a, b in zip(cuts, cuts[1:]) if b > a]
        seen = context.frame.depth_range()
        for index, (a, b) in enumerate(reversed(layers)):
            farthest = index == 0
            target = context.scene_target(("dof-layer", index), context.size)
            layer_camera = replace(camera, near=a, far=None if math.isinf(b) else b)
            context.draw_scene(target, projection=layer_camera.projection_matrix(context.aspect),
                               clear=None if farthest else (0.0, 0.0, 0.0, 0.0))
            color = target.color_textures[0]
            color.build_mipmaps()
            params = self._coc_params(context, a, layer_camera.far)
            if farthest:  # opaque: its empty pixels are the background, blurred like the far plane
                program = self._pass("dof/simple.frag.glsl")
            else:
                program = self._pass("dof/simple.frag.glsl", PREMULTIPLIED=True, blend="premultiplied")
                nearest = a if seen is None else min(max(seen[0], a), b)
                params["u_empty_coc"] = min(float(thin_lens_coc(camera, nearest)) / camera.sensor_height,
                                            self.options.max_coc)
            program.draw(destination, textures=self._textures(target, color), params=params, skip_missing=True)

    def _ground_truth(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        camera = context.view.camera.camera
        count = int(self.options.lens_samples)
        eye = context.scene_target("dof-lens", context.size)
        total = context.chain.target(context.size, "dof-accumulation", "rgba32f")
        total.clear(color=(0.0, 0.0, 0.0, 0.0))
        add = self._pass("post/scale.frag.glsl", blend="additive")
        base = context.frame.view_matrix
        for offset in lens_offsets(camera, count):
            context.draw_scene(eye, view_matrix=transforms.translation((-offset[0], -offset[1], 0.0)) @ base,
                               projection=sheared_projection(camera, context.aspect, offset))
            add.draw(total, textures={"u_color": eye.color_textures[0]}, params={"u_weight": 1.0 / count})
        self._pass("post/scale.frag.glsl").draw(destination, textures={"u_color": total.color_textures[0]},
                                                 params={"u_weight": 1.0})

    def _gather(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        width, height = context.size
        params = self._coc_params(context, context.near, context.far)
        prepared = context.chain.target(context.size, "dof-prepared")
        self._pass("dof/gather_prepare.frag.glsl").draw(
            prepared, textures={"u_color": (source, self._point), "u_depth": (context.hdr.depth_texture, self._point)},
            params={**params, "u_pixels": float(height)}, skip_missing=True)
        largest_radius = 0.5 * self.options.max_coc * height
        tiles = context.chain.target((-(-width // TILE), -(-height // TILE)), "dof-tiles")
        self._pass("dof/gather_tiles.frag.glsl", TILE=TILE).draw(
            tiles, textures={"u_prepared": (prepared.color_textures[0], self._point)},
            params={"u_reach": max(1, math.ceil(largest_radius / TILE))})
        self._pass("dof/gather_blur.frag.glsl").draw(
            destination, textures={"u_prepared": (prepared.color_textures[0], self._point),
                                   "u_tiles": (tiles.color_textures[0], self._point)},
            params={"u_samples": int(self.options.gather_samples)})

    # -- shared pieces ---------------------------------------------------------------
    def _coc_params(self, context: PostContext, near: float, far: float | None) -> dict[str, object]:
        camera = context.view.camera.camera
        scale, bias = coc_scale_bias(camera, near, far)
        height = camera.sensor_height
        return {"u_coc": (scale / height, bias / height), "u_max_coc": float(self.options.max_coc),
                "u_aspect": float(context.aspect)}

    def _textures(self, target: RenderTarget, color: Texture2D) -> dict[str, tuple]:
        return {"u_color": (color, self._mipmapped), "u_depth": (target.depth_texture, self._point)}

    def _pass(self, fragment: str, *, blend: str = "opaque", **defines) -> FullscreenPass:
        defines = {k: v for k, v in defines.items() if v}
        key = (fragment, blend, tuple(sorted(defines.items())))
        p = self._passes.get(key)
        if p is None:
            p = self._passes[key] = FullscreenPass(self.device, fragment, defines=defines,
                                                   state=FULLSCREEN_STATE.replace(blend=blend))
        return p
