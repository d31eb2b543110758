"""The ``demoengine`` command line: a thin shell over the library.

    demoengine info [FILE] [--json]              the device, or what a scene file holds
    demoengine validate FILE [--json]            every problem in a scene file (exit 2 if it has errors)
    demoengine render DEMO|FILE -o x.png [--time T] [--animation A]   a built-in demo at a time, or any scene file
    demoengine video DEMO -o x.mp4 [--seconds S --fps F --size WxH]   a demo as a video (resumable)
    demoengine save DEMO FILE                    a demo that plays from a timeline as a scene file
    demoengine view DEMO|FILE                    a demo or scene file in a window: play, scrub, tune, reload
    demoengine convert IN OUT                    a content tool's file (or a scene file) to glTF or USD
                                                 (the formats: io/formats.py's registry)
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import warnings
from pathlib import Path

from .errors import AllocationError, ConfigError, DemoEngineError

_SIZE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_size(text: str) -> tuple[int, int]:
    """Parse ``"WIDTHxHEIGHT"`` into positive integers."""
    match = _SIZE.match(text)
    if not match or int(match[1]) < 1 or int(match[2]) < 1:
        raise ConfigError(f"size {text!r} is not WIDTHxHEIGHT with positive integers", hint="e.g. --size 640x360")
    return int(match[1]), int(match[2])


def size_argument(text: str) -> tuple[int, int]:
    """``--size``: WIDTHxHEIGHT, checked as the arguments are read."""
    try:
        return parse_size(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(exc.what) from None


class _LazyHelp(str):
    """A help text made only when help is printed (it names the demos and their options, which importing
    costs most of a second): the parser fills it in before it formats its help."""

    def __new__(cls, make):
        text = super().__new__(cls, "...")
        text.make = make
        return text


def _demos() -> dict:
    from .demos import DEMOS  # the engine's heaviest import: made when a command needs it, not to parse
    return DEMOS


def _formats_help(lead: str, *, writing: bool = False, converted: bool | None = False,
                  demos: bool = False) -> _LazyHelp:
    """A help text naming the formats io/formats.py's registry reads (or writes), made when printed;
    ``demos``: a demo's name is taken too."""
    def make() -> str:
        from .io.formats import describe
        head = f"a demo ({', '.join(_demos())}) or {lead}" if demos else lead
        return f"{head}: {describe(writing=writing, converted=converted)}"
    return _LazyHelp(make)


class _Parser(argparse.ArgumentParser):
    """argparse with every misuse reported in one line (argparse prints its usage first, which buries
    what was wrong), a hint where a value starting with '-' was taken for an option, and help texts
    that import the demos made only when help is printed."""

    def format_help(self) -> str:
        for action in self._actions:
            if isinstance(action.help, _LazyHelp):
                action.help = action.help.make()
        return super().format_help()

    def error(self, message: str):
        option = re.match(r"argument (--[\w-]+)(?:/[-\w]+)?: expected one argument$", message)
        if option:
            message += f" (a value starting with '-' goes after '=': {option[1]}=-VALUE)"
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _print_table(rows: dict) -> None:
    width = max(map(len, rows))
    for key, value in rows.items():
        print(f"{key:<{width}}  {value}")


def _command_info(args) -> int:
    if args.validate and args.file is None:
        raise ConfigError("info --validate checks a scene file: give its path", hint="demoengine info FILE --validate")
    if args.file is None:
        from .gpu import Device
        with Device.headless() as device:
            caps = device.capabilities.as_dict()
        if args.json:
            print(json.dumps(caps))
        else:
            _print_table(caps)
        return 0
    if args.validate:
        return _command_validate(args)
    from .io import format_of, read_asset
    from .io.summary import node_tree, summarize
    asset = read_asset(args.file, _loading(args))
    summary = summarize(asset)
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{args.file}: {format_of(args.file).name} from {asset.generator or 'an unknown tool'}")
    for line in node_tree(asset):
        print("  " + line)
    rows = {k: v for k, v in summary.items() if k not in ("animations", "bounds")}
    rows["animations"] = ", ".join(f"{a['name'] or '(unnamed)'} {a['duration']:.2f} s ({a['channels']} channels)"
                                   for a in summary["animations"]) or "none"
    bounds = summary["bounds"]
    rows["bounds"] = "none" if bounds is None else \
        f"min {[round(v, 4) for v in bounds['min']]} max {[round(v, 4) for v in bounds['max']]}"
    _print_table(rows)
    return 0


def _command_validate(args) -> int:
    from .io.validation import validate
    report = validate(args.file)
    if args.json:
        print(json.dumps(report.as_dict()))
    else:
        print("\n".join(report.lines()))
    return 0 if report.valid else 2


#: Options of ``render`` that only a scene file takes (a demo sets its own), with their defaults.
FILE_OPTIONS = {"animation": None, "camera": None, "background": None, "exposure": None, "environment": None,
                "turntable": None, "variant": None, "allow_outside": None, "purpose": None}
#: Seconds a video of a still scene file takes to circle it, when no length is asked for.
STILL_TURNTABLE = 8.0


def _file_looks(args) -> dict:
    """The scene-file options (FILE_OPTIONS) the command line gave, by name."""
    return {name: value for name in FILE_OPTIONS if (value := getattr(args, name)) is not None}


def demo_options(pairs: list[str] | None) -> dict[str, str]:
    """``--option NAME=VALUE`` arguments as a dict (the demo checks names and values)."""
    options = {}
    for pair in pairs or ():
        name, equals, value = pair.partition("=")
        if not equals or not name.strip():
            raise ConfigError(f"--option {pair!r} is not NAME=VALUE", hint="for example --option skin=modern")
        options[name.strip()] = value.strip()
    return options


def _render_image(renderer, args):
    """``render``'s image and what it shows: the demo or file its arguments name, at ``--size`` or the
    demo's own size, its frame at ``--time``, or with ``--sheet N`` a contact sheet of N frames at even
    times over its timeline (each the middle of its share), three across."""
    from .demos import open_demo
    from .output import contact_sheet
    demo = open_demo(args.scene, renderer.device, demo_options(args.option), looks=_file_looks(args))
    try:
        size = args.size or demo.size
        _check_size_fits(renderer.device, size)
        if not args.sheet:
            return _frame(demo, renderer, args.time, size, args.msaa), f"{size[0]}x{size[1]}, t = {args.time:g} s"
        length = demo.duration or 0.0
        times = [length * (k + 0.5) / args.sheet for k in range(args.sheet)]
        sheet = contact_sheet([_frame(demo, renderer, t, size, args.msaa) for t in times],
                              [f"{t:.2f} s" for t in times])
        return sheet, f"{sheet.shape[1]}x{sheet.shape[0]}, {args.sheet} frames over {length:g} s"
    finally:
        demo.release()


def _frame(demo, renderer, time: float, size, msaa):
    """One frame of ``demo``, drawn without multisampling (saying so) where the device cannot hold its
    samples."""
    try:
        return demo.render(renderer, time, size, msaa=msaa)
    except AllocationError as exc:
        if not msaa:
            raise
        print(f"demoengine: warning: {exc.what}; drawing it without multisampling", file=sys.stderr)
        return demo.render(renderer, time, size, msaa=0)


def _check_size_fits(device, size: tuple[int, int]) -> None:
    width, height = device.capabilities.max_image_size
    if not (size[0] <= width and size[1] <= height):
        raise ConfigError(f"image size {size[0]}x{size[1]} is larger than this device draws ({width}x{height})",
                          hint="its texture, renderbuffer and viewport limits bound the image")


def seconds(text: str) -> float:
    """Parse a time in seconds: a finite number, zero or more."""
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is before the start (times are 0 or more seconds)")
    return value


def positive(text: str) -> float:
    """Parse a finite number above zero (a length, a frame rate)."""
    value = _finite(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not above zero")
    return value


def _whole(most: int):
    """A parser of whole numbers from 1 to ``most`` (rays and directions: 65536; a sheet's frames: 24)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not 1 <= value <= most:
            raise argparse.ArgumentTypeError(f"{text!r} is not between 1 and {most}")
        return value
    return parse


_count, _sheet_count = _whole(65536), _whole(24)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _view_param(name: str):
    """The View's declaration of a field (render/view.py): the command line checks against it and its help
    states its default, rather than typing either again."""
    from .params import declared
    from .render import View
    return declared(View)[name]


def _as_declared(name: str, value, text: str):
    param = _view_param(name)
    try:
        return param.check(value)
    except ConfigError:
        raise argparse.ArgumentTypeError(f"{text!r}: {name} is {param.describe()}") from None


def _declared_help(name: str, lead: str) -> _LazyHelp:
    """``lead`` with the View's default of field ``name``, made when help is printed."""
    def make() -> str:
        default = _view_param(name).default
        shown = ",".join(f"{v:g}" for v in default) if isinstance(default, tuple) else f"{default:g}"
        return f"{lead} (default {shown})"
    return _LazyHelp(make)


def color(text: str) -> tuple[float, float, float]:
    """A background argument: three linear numbers ``R,G,B``, or an sRGB ``#RRGGBB``, checked against the
    View's declaration of its background."""
    from .colorspace import srgb_decode
    text = text.strip()
    if re.fullmatch(r"#[0-9A-Fa-f]{6}", text):
        encoded = [int(text[i:i + 2], 16) / 255.0 for i in (1, 3, 5)]
        return tuple(float(v) for v in srgb_decode(encoded))
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} is not R,G,B or #RRGGBB")
    return _as_declared("background", tuple(_finite(part) for part in parts), text)


def exposure(text: str) -> float:
    """An exposure argument, checked against the View's declaration of exposure."""
    return _as_declared("exposure", _finite(text), text)


def _command_render(args) -> int:
    from .gpu import Device
    from .output import check_destination, write_image
    from .render import Renderer

    check_destination(args.output)  # a malformed destination is reported before a device is made
    with Device.headless() as device:
        renderer = Renderer(device)
        try:
            image, shown = _render_image(renderer, args)
        finally:
            renderer.release()
        renderer_name = device.capabilities.renderer
    path = write_image(Path(args.output), image)
    print(f"wrote {path} ({shown}, {renderer_name})")
    return 0


def _command_video(args) -> int:
    from .demos import open_demo
    from .farm import render_frames_in_processes, render_frames_on_ray
    from .gpu import Device
    from .render import Renderer
    from .video import VideoSettings, container_of, make_video, progress_bar, render_frames

    from .output import check_destination
    size = args.size
    container_of(args.output)
    check_destination(args.output)
    progress = None if args.quiet else progress_bar(sys.stderr)
    with Device.headless() as device:
        _check_size_fits(device, size)
        renderer = Renderer(device)
        options = demo_options(args.option)
        looks = _file_looks(args)
        demo = open_demo(args.demo, device, options, looks=looks)
        if demo.duration == 0 and args.seconds is None and hasattr(demo, "turntable"):  # a still scene file
            demo.release()
            looks["turntable"] = STILL_TURNTABLE
            print(f"demoengine: a still scene: circling it once in {STILL_TURNTABLE:g} s (--turntable S, or "
                  "--seconds S for a still video)", file=sys.stderr)
            demo = open_demo(args.demo, device, options, looks=looks)
        try:
            seconds = args.seconds if args.seconds is not None else demo.duration
            settings = VideoSettings(args.demo, size, args.fps, max(1, round(seconds * args.fps)), args.msaa, options,
                                     looks)
            if args.ray is not None:
                def draw():
                    return render_frames_on_ray(args.demo, args.output, settings, args.ray, workers=args.workers,
                                                progress=progress)
            elif args.workers > 1:
                def draw():
                    return render_frames_in_processes(args.demo, args.output, settings, args.workers,
                                                      progress=progress)
            else:
                def draw():
                    return render_frames(demo, renderer, args.output, settings, progress)
            path = make_video(args.output, settings, draw, keep_frames=args.keep_frames)
        finally:
            demo.release()
            renderer.release()
    workers = f", Ray at {args.ray}" if args.ray is not None else f", {args.workers} processes" if args.workers > 1 \
        else ""
    print(f"wrote {path} ({settings.frames} frames, {size[0]}x{size[1]} at {args.fps:g} fps{workers})")
    return 0


def _command_view(args) -> int:
    from .demos import open_demo
    from .viewer.app import run_viewer
    size = args.size
    options = demo_options(args.option)
    looks = _file_looks(args)
    run_viewer(lambda device: open_demo(args.scene, device, options, looks=looks), size=size, kind=args.window,
               frames=args.frames, screenshot=args.screenshot, record=args.record, title=f"demoengine: {args.scene}",
               loop=not args.once)
    return 0


def _command_save(args) -> int:
    from .demos import get_demo
    from .demos.saved import save_demo
    from .gpu import Device
    with Device.headless() as device:
        demo = get_demo(args.demo, device, demo_options(args.option))
        try:
            path = save_demo(demo, args.output)
        finally:
            demo.release()
    print(f"wrote {path} (the {args.demo} demo: its scene, view and timeline; render it as any demo)")
    return 0


def _command_convert(args) -> int:
    from .io.convert import ConvertOptions, convert
    path = convert(args.input, args.output, ConvertOptions(scale=args.scale, up=args.up), _loading(args))
    print(f"wrote {path}")
    return 0


def _command_bake_ao(args) -> int:
    from .bake import bake_file
    from .geometry.occlusion import rays_available
    rays = args.rays or _default_rays()
    method = args.method.replace("-", "_")
    if method == "auto":
        method = "rays" if rays_available() else "depth_maps"

    def bar(done: int, total: int) -> None:
        filled = int(30 * done / total)
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (30 - filled)}] {done}/{total} vertices")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()
    from contextlib import nullcontext
    from .gpu import Device
    with nullcontext() if method == "rays" else Device.headless() as device:  # depth maps draw on the GPU
        path = bake_file(args.input, args.output, rays=rays, max_distance=args.max_distance, method=method,
                         bent_normals=args.bent_normals, device=device, alone=args.alone, mesh=args.mesh,
                         progress=None if args.quiet else bar)
    print(f"wrote {path} (ambient occlusion from {rays} {'rays' if method == 'rays' else 'depth maps'} "
          "a vertex)")
    return 0


def _default_rays() -> int:
    """The occlusion bake's own default count (geometry/occlusion.py), not typed again here."""
    from .geometry.occlusion import DEFAULT_RAYS
    return DEFAULT_RAYS


def _file_options(parser: argparse.ArgumentParser) -> None:
    """The options only a scene file takes (FILE_OPTIONS): which animation and camera, and its looks."""
    parser.add_argument("--animation", default=None, metavar="NAME|INDEX|all",
                        help="which of a file's animations plays (default the first)")
    parser.add_argument("--camera", default=None, metavar="NAME|INDEX",
                        help="which of a file's cameras looks (default the first; none: one that frames the model). "
                             "The camera's view is fitted to the output by widening the field of view, never "
                             "stretched")
    parser.add_argument("--background", type=color, default=None, metavar="R,G,B|#RRGGBB",
                        help=_declared_help("background", "a file's background: linear RGB numbers, or an sRGB "
                                                          "hex colour"))
    parser.add_argument("--exposure", type=exposure, default=None, metavar="E",
                        help=_declared_help("exposure", "scale from a file's radiance to display values"))
    parser.add_argument("--environment", default=None, metavar="studio|sky|barn|PATH",
                        help="light a file by an environment: a built-in one, or a .hdr / .exr panorama "
                             "(the hdr extra), in place of the ambient hemisphere (and of the sun a file "
                             "without lights gets)")
    parser.add_argument("--variant", default=None, metavar="NAME",
                        help="draw a file's material variant NAME (KHR_materials_variants; `info FILE` lists them)")
    parser.add_argument("--turntable", type=positive, default=None, metavar="S",
                        help="circle a file's model with the framing camera once every S seconds (a video of a "
                             "still file does, in 8 s, when no --seconds is given)")
    _load_options(parser)


def _load_options(parser: argparse.ArgumentParser) -> None:
    """How a file is loaded (io.LoadOptions): whether it may read outside its folder, which USD purpose."""
    parser.add_argument("--allow-outside", action="store_const", const=True, default=None,
                        help="let a trusted file read textures, buffers and layers outside its own folder")
    parser.add_argument("--purpose", choices=("render", "proxy"), default=None,
                        help="which of a USD stage's purposes is drawn (default render; guides never)")


def _loading(args):
    """The LoadOptions the command line asked for."""
    from .io import LoadOptions
    return LoadOptions(allow_outside=bool(args.allow_outside), purpose=args.purpose or "render")


def _msaa_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--msaa", type=_samples, default=4, metavar="N",
                        help="samples per pixel, 0 to 16, capped by the device (default 4: files are for keeping; "
                             "the library's real-time default is none on a software rasterizer)")


def _demo_option(parser: argparse.ArgumentParser) -> None:
    def listed():
        choices = "; ".join(f"{name}: " + ", ".join(f"{p.name}={'|'.join(p.choices) or p.kind}" for p in demo.options)
                            for name, demo in _demos().items() if demo.options)
        return f"one of a demo's options, repeatable ({choices})"
    parser.add_argument("--option", action="append", default=None, metavar="NAME=VALUE", help=_LazyHelp(listed))


def _samples(text: str) -> int:
    """Parse a sample count, checked against the View's declaration of msaa."""
    param = _view_param("msaa")
    try:
        samples = param.check(int(text))
    except (ValueError, ConfigError):
        raise argparse.ArgumentTypeError(f"{text!r} is not {param.describe().removesuffix(', or None')}") from None
    if samples & (samples - 1):
        raise argparse.ArgumentTypeError(f"{text!r} is not a sample count GL draws with: 0, 1, 2, 4, 8 or 16")
    return samples


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``demoengine`` command."""
    parser = _Parser(prog="demoengine", description="A real-time demo engine after the GeForce FX demo suite.")
    commands = parser.add_subparsers(dest="command", required=True)

    info = commands.add_parser("info", help="print the OpenGL device's capabilities, or what a scene file holds")
    info.add_argument("file", nargs="?", help=_formats_help("a scene file"))
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.add_argument("--validate", action="store_true", help="check the whole file and list every problem "
                      "(as the validate command)")
    _load_options(info)
    info.set_defaults(run=_command_info)

    check = commands.add_parser("validate", help="check a scene file completely and list every problem "
                                "(exit status 2 when it has errors)")
    check.add_argument("file", help="a .gltf or .glb file")
    check.add_argument("--json", action="store_true", help="print one JSON object")
    check.set_defaults(run=_command_validate)

    render = commands.add_parser("render", help="render a scene to an image")
    render.add_argument("scene", help=_formats_help("a scene file", demos=True))
    render.add_argument("-o", "--output", required=True, help="image file to write (.png, .jpg, ...)")
    render.add_argument("--size", type=size_argument, default=None,
                        help="WIDTHxHEIGHT in pixels (default: the demo's own, 960x540 for the 16:9 demos; a file's "
                             "camera's aspect, or 512x512)")
    render.add_argument("--time", type=seconds, default=0.0, help="seconds into the demo or animation (default 0)")
    render.add_argument("--sheet", type=_sheet_count, default=None, metavar="N",
                        help="a contact sheet instead: N frames at even times over the timeline, three across, "
                             "each --size")
    _file_options(render)
    _msaa_option(render)
    _demo_option(render)
    render.set_defaults(run=_command_render)

    video = commands.add_parser("video", help="render a demo to a video (the video extra); resumes if interrupted")
    video.add_argument("demo", help=_formats_help("a scene file (a saved demo's, or any)", demos=True))
    video.add_argument("-o", "--output", required=True, help="video file to write (.mp4, .mkv, .mov)")
    video.add_argument("--seconds", type=positive, default=None, help="length (default: the demo's timeline)")
    video.add_argument("--fps", type=positive, default=30.0, help="frames per second (default 30)")
    video.add_argument("--size", type=size_argument, default=(1280, 720),
                       help="WIDTHxHEIGHT, even numbers (default 1280x720)")
    video.add_argument("--keep-frames", action="store_true", help="keep the PNG frames folder after encoding")
    video.add_argument("--quiet", action="store_true", help="no progress bar")
    video.add_argument("--workers", type=_count, default=1, metavar="N",
                       help="render frames in N processes, each with its own device (default 1); with --ray "
                            "local, the CPUs of the Ray started here")
    video.add_argument("--ray", default=None, metavar="ADDRESS|local",
                       help="render frames as tasks on the Ray cluster at ADDRESS (ray://host:10001, auto), or on "
                            "a Ray started here (local); the farm extra")
    _file_options(video)
    _msaa_option(video)
    _demo_option(video)
    video.set_defaults(run=_command_video)

    view = commands.add_parser("view", help="open a demo or a scene file in a window (the viewer extra): play, "
                               "scrub, orbit, tune its parameters, reload edited shaders")
    view.add_argument("scene", help=_formats_help("a scene file", demos=True))
    view.add_argument("--size", type=size_argument, default=(1280, 720),
                      help="the window's WIDTHxHEIGHT (default 1280x720)")
    view.add_argument("--record", default=None, metavar="FILE",
                      help="on closing, save the demo with the edited values as a timeline snapshot (.glb/.gltf)")
    view.add_argument("--frames", type=_count, default=None, metavar="N", help="close after N frames")
    view.add_argument("--screenshot", default=None, metavar="PNG",
                      help="write the window (the panel too) on closing; F12 writes the scene alone")
    view.add_argument("--window", choices=("pyglet", "headless"), default="pyglet",
                      help="the window library: pyglet (a desktop window) or headless (no display: with --frames)")
    view.add_argument("--once", action="store_true", help="play the timeline once and stop (default: loop)")
    _file_options(view)
    _demo_option(view)
    view.set_defaults(run=_command_view)

    save = commands.add_parser("save", help="write a demo that plays from a timeline (toys) as a scene file that "
                               "plays the same: render FILE --time T")
    save.add_argument("demo", help=_LazyHelp(lambda: f"which demo ({', '.join(_demos())})"))
    save.add_argument("output", help="the .gltf or .glb file to write")
    _demo_option(save)
    save.set_defaults(run=_command_save)

    bake = commands.add_parser("bake-ao", help="bake ambient occlusion into a scene file's meshes (_OCCLUSION per "
                               "vertex): rays with embreex (the bake extra), else GPU depth maps")
    bake.add_argument("input", help=_formats_help("the scene file to read"))
    bake.add_argument("output", help=_formats_help("the scene file to write", writing=True))
    bake.add_argument("--rays", type=_count, default=None, metavar="N", help=_LazyHelp(
        lambda: f"rays (or depth-map directions) a vertex (default {_default_rays()})"))
    bake.add_argument("--max-distance", type=positive, default=None, metavar="D",
                      help="how far a ray looks for occluders, in the file's units (default: any distance)")
    bake.add_argument("--method", choices=("auto", "rays", "depth-maps"), default="auto",
                      help="rays (embreex), depth maps (GPU), or auto: rays where embreex is installed")
    bake.add_argument("--bent-normals", action="store_true", help="also store the mean open direction (_BENT_NORMAL)")
    bake.add_argument("--alone", action="store_true", help="occlude each mesh by itself only (default: by the whole "
                      "scene, every node's mesh where it stands)")
    bake.add_argument("--mesh", metavar="NAME", help="bake only this mesh (a mesh or node name); the others still "
                      "occlude it and keep what they have")
    bake.add_argument("--quiet", action="store_true", help="no progress bar")
    bake.set_defaults(run=_command_bake_ao)

    convert = commands.add_parser("convert", help="convert a model from a content tool's format (or a scene file) to "
                                  "a scene file")
    convert.add_argument("input", help=_formats_help("the file to read", converted=None))
    convert.add_argument("output", help=_formats_help("the file to write", writing=True))
    convert.add_argument("--scale", type=positive, default=1.0, metavar="S",
                         help="scale the model (e.g. 0.01 for a file in centimetres: glTF is in metres)")
    convert.add_argument("--up", choices=("y", "z"), default="y",
                         help="the file's up axis (z: turned so +Z becomes glTF's +Y up)")
    _load_options(convert)
    convert.set_defaults(run=_command_convert)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None, *, default=warnings.showwarning):
    """The engine's warnings as one line each, in the words they were given (Python's own format adds
    the engine's file, line and source line, which say nothing to a user); others as Python shows them."""
    if category.__module__.split(".")[0] == "demoengine":
        print(f"demoengine: warning: {message}", file=sys.stderr if file is None else file)
    else:
        default(message, category, filename, lineno, file, line)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (2 for a reported error)."""
    shown, warnings.showwarning = warnings.showwarning, _show_warning
    try:
        args = build_parser().parse_args(argv)  # (a Ctrl-C while a command imports the engine: one line too)
        return args.run(args)
    except DemoEngineError as exc:
        print(f"demoengine: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # what was written is whole (atomic files; a video resumes)
        print("demoengine: interrupted", file=sys.stderr)
        return 130
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    sys.exit(main())
