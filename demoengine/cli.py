"""The ``demoengine`` command line: a thin shell over the library.

    demoengine info                    the device's capabilities
    demoengine render check -o x.png   the built-in check scene
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from .errors import ConfigError, DemoEngineError

_SIZE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")
#: Scenes ``render`` knows by name.
SCENES = ("check",)


def parse_size(text: str) -> tuple[int, int]:
    """Parse ``"WIDTHxHEIGHT"`` into positive integers."""
    match = _SIZE.match(text)
    if not match or int(match[1]) < 1 or int(match[2]) < 1:
        raise ConfigError(f"size {text!r} is not WIDTHxHEIGHT with positive integers", hint="e.g. --size 640x360")
    return int(match[1]), int(match[2])


def _command_info(args) -> int:
    from .gpu import Device

    with Device.headless() as device:
        caps = device.capabilities.as_dict()
    if args.json:
        print(json.dumps(caps))
    else:
        width = max(map(len, caps))
        for key, value in caps.items():
            print(f"{key:<{width}}  {value}")
    return 0


def _command_render(args) -> int:
    from .demos.check import render_check
    from .gpu import Device
    from .output import write_image
    from .render import Renderer

    size = parse_size(args.size)
    with Device.headless() as device:
        limit = device.capabilities.max_texture_size
        if not (size[0] <= limit and size[1] <= limit):
            raise ConfigError(f"image size {size[0]}x{size[1]} is outside 1..{limit}",
                              hint="the device's largest texture size bounds the image")
        renderer = Renderer(device)
        image = render_check(renderer, size)
        renderer.release()
    path = write_image(Path(args.output), image)
    print(f"wrote {path} ({size[0]}x{size[1]}, {device.capabilities.renderer})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``demoengine`` command."""
    parser = argparse.ArgumentParser(prog="demoengine", description="A real-time demo engine after the "
                                     "GeForce FX demo suite.")
    commands = parser.add_subparsers(dest="command", required=True)

    info = commands.add_parser("info", help="print the OpenGL device's capabilities")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(run=_command_info)

    render = commands.add_parser("render", help="render a scene to an image")
    render.add_argument("scene", choices=SCENES, help="the scene to render")
    render.add_argument("-o", "--output", required=True, help="image file to write (.png, .jpg, ...)")
    render.add_argument("--size", default="512x512", help="WIDTHxHEIGHT in pixels (default 512x512)")
    render.set_defaults(run=_command_render)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (2 for a reported error)."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except DemoEngineError as exc:
        print(f"demoengine: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
