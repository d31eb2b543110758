"""Rendering a demo to a video file, resumably.

Frames go first into a folder beside the video (``toys.mp4.frames/``), each
PNG written atomically, with a manifest of the settings; an interrupted
render starts again at the first missing frame. When every frame is there
they are encoded with ffmpeg (imageio-ffmpeg, the ``video`` extra) into a
temporary file renamed over the video, and the folder is removed.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .errors import ConfigError, DemoEngineError, OutputError
from .output import atomic_path, write_image

#: Container by suffix: (ffmpeg format, video codec).
CONTAINERS = {".mp4": ("mp4", "libx264"), ".mkv": ("matroska", "libx264"), ".mov": ("mov", "libx264")}
MANIFEST = "manifest.json"


#: The most frames one video renders: 24 hours at 30 fps, a frames folder of 2.6 M files at most.
MAX_FRAMES = 24 * 3600 * 30


@dataclass(frozen=True)
class VideoSettings:
    """What a video is rendered with; a frames folder holds frames of one setting only."""

    demo: str
    size: tuple[int, int]
    fps: float
    frames: int
    msaa: int | None = None  # samples per pixel (None: the renderer's default)
    options: dict = field(default_factory=dict)  # the demo's options (DawnDemo's skin)
    looks: dict = field(default_factory=dict)  # a scene file's (open_demo's looks: its camera, a turntable)

    def __post_init__(self):
        width, height = self.size
        if width % 2 or height % 2:
            raise ConfigError(f"video size {width}x{height} has an odd side",
                              hint="H.264 in yuv420p needs even widths and heights, e.g. 1280x720")
        if not 0 < self.fps <= 240:
            raise ConfigError(f"video fps {self.fps} is outside (0, 240]")
        if self.frames < 1:
            raise ConfigError("a video needs at least one frame", hint="raise --seconds or --fps")
        if self.frames > MAX_FRAMES:
            raise ConfigError(f"a video of {self.frames:,} frames ({self.frames / self.fps / 3600:.1f} hours at "
                              f"{self.fps:g} fps) is more than the {MAX_FRAMES:,} frames one folder holds",
                              hint="lower --seconds or --fps, or render it in parts")

    def time_of(self, frame: int) -> float:
        """Seconds into the demo at which ``frame`` is taken."""
        return frame / self.fps


@dataclass
class Progress:
    """Where a render stands, passed to the progress callback after each frame."""

    done: int          # frames present, resumed ones included
    total: int
    rendered: int      # frames rendered by this run
    seconds: float     # wall time of this run so far

    @property
    def frames_per_second(self) -> float:
        """This run's rendering rate."""
        return self.rendered / self.seconds if self.seconds > 0 else 0.0

    @property
    def remaining_seconds(self) -> float:
        """Estimated seconds until every frame is rendered (inf before the first)."""
        rate = self.frames_per_second
        return (self.total - self.done) / rate if rate > 0 else float("inf")


def frames_folder(path: str | Path) -> Path:
    """The folder that holds a video's frames while it renders."""
    path = Path(path)
    return path.with_name(path.name + ".frames")


def container_of(path: str | Path) -> tuple[str, str]:
    """(ffmpeg format, codec) for a video path's suffix."""
    path = Path(path)
    container = CONTAINERS.get(path.suffix.lower())
    if container is None:
        raise ConfigError(f"cannot tell a video format from the suffix {path.suffix!r}",
                          where=str(path), hint="use one of " + ", ".join(CONTAINERS))
    return container


def _encoder():
    try:
        import imageio_ffmpeg
    except ImportError:
        raise DemoEngineError("writing video needs imageio-ffmpeg, which is not installed",
                              hint="pip install 'demoengine[video]'") from None
    return imageio_ffmpeg


def _prepare_folder(folder: Path, settings: VideoSettings) -> None:
    manifest = folder / MANIFEST
    wanted = json.loads(json.dumps(asdict(settings)))  # as the manifest holds it (tuples as lists)
    if folder.is_dir() and manifest.is_file():
        try:
            held = json.loads(manifest.read_text())
        except (OSError, json.JSONDecodeError):
            held = None
        if held != wanted:
            raise ConfigError(f"{folder} holds frames of another render ({held})",
                              where=str(folder), hint="render with the same settings to resume, or delete it")
        return
    try:
        folder.mkdir(exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot make the frames folder ({exc.strerror})", where=str(folder),
                          hint="check the folder's permissions") from None
    with atomic_path(manifest) as temporary:
        temporary.write_text(json.dumps(wanted))


def prepare_frames(path: str | Path, settings: VideoSettings) -> Path:
    """The video's frames folder, made (with its manifest) or checked to hold frames of ``settings``."""
    folder = frames_folder(path)
    if not folder.parent.is_dir():
        raise OutputError(f"folder {folder.parent} does not exist", where=str(path),
                          hint="create the folder first or write somewhere else")
    _prepare_folder(folder, settings)
    return folder


def frame_path(folder: Path, frame: int) -> Path:
    """Where frame ``frame`` is kept in a frames folder."""
    return folder / f"{frame:06d}.png"


def write_frame(folder: Path, frame: int, image: np.ndarray) -> None:
    """Write one rendered frame into the folder, atomically."""
    write_image(frame_path(folder, frame), image)


def missing_frames(folder: Path, settings: VideoSettings) -> list[int]:
    """The frames not yet whole in the folder, in order."""
    return [frame for frame in range(settings.frames) if not frame_is_whole(frame_path(folder, frame), settings.size)]


def render_frames(demo, renderer, path: str | Path, settings: VideoSettings,
                  progress: Callable[[Progress], None] | None = None) -> Path:
    """Render every frame missing from the video's frames folder; return the folder."""
    folder = prepare_frames(path, settings)
    start, rendered = time.perf_counter(), 0
    missing = set(missing_frames(folder, settings))
    for frame in range(settings.frames):
        if frame in missing:
            write_frame(folder, frame, demo.render(renderer, settings.time_of(frame), settings.size,
                                                   msaa=settings.msaa))
            rendered += 1
        if progress is not None:
            progress(Progress(frame + 1, settings.frames, rendered, time.perf_counter() - start))
    return folder


def frame_is_whole(path: Path, size: tuple[int, int]) -> bool:
    """Whether a rendered frame is there, of ``size``, and undamaged (every
    PNG chunk's checksum holds), so that resuming re-renders a frame that a
    crash or a full disk left empty or cut short."""
    from PIL import Image
    try:
        with Image.open(path) as picture:
            if picture.size != tuple(size) or picture.format != "PNG":
                return False
            picture.verify()
        return True
    except (OSError, SyntaxError, ValueError):  # Pillow's verify() reports damage as any of these
        return False


def encode(folder: Path, path: str | Path, settings: VideoSettings) -> Path:
    """Encode the folder's frames into ``path`` (atomically)."""
    from PIL import Image

    path = Path(path)
    fmt, codec = container_of(path)
    ffmpeg = _encoder()
    with atomic_path(path) as temporary:
        writer = ffmpeg.write_frames(str(temporary), settings.size, fps=settings.fps, codec=codec,
                                     pix_fmt_in="rgb24", pix_fmt_out="yuv420p", quality=8,
                                     macro_block_size=1, output_params=["-f", fmt])
        writer.send(None)
        try:
            for frame in range(settings.frames):
                writer.send(_frame_bytes(frame_path(folder, frame), settings.size))
        finally:
            writer.close()
    return path


def _frame_bytes(path: Path, size: tuple[int, int]) -> bytes:
    from PIL import Image
    try:
        with Image.open(path) as picture:
            pixels = np.asarray(picture.convert("RGB"))
    except (OSError, SyntaxError, ValueError) as exc:
        raise OutputError(f"frame {path.name} cannot be read ({exc})", where=str(path.parent),
                          hint="run the command again: damaged frames are rendered again") from None
    if pixels.shape[:2] != (size[1], size[0]):
        raise OutputError(f"frame {path.name} is {pixels.shape[1]}x{pixels.shape[0]}, not {size[0]}x{size[1]}",
                          where=str(path.parent), hint="run the command again: wrong frames are rendered again")
    return np.ascontiguousarray(pixels).tobytes()


def render_video(demo, renderer, path: str | Path, settings: VideoSettings, *,
                 progress: Callable[[Progress], None] | None = None, keep_frames: bool = False) -> Path:
    """Render (or resume) the frames and encode them into ``path``."""
    return make_video(path, settings, lambda: render_frames(demo, renderer, path, settings, progress),
                      keep_frames=keep_frames)


def make_video(path: str | Path, settings: VideoSettings, draw_frames: Callable[[], Path], *,
               keep_frames: bool = False) -> Path:
    """Check that ``path`` can be encoded, ``draw_frames()`` (into the frames folder it returns), encode
    them into ``path`` and remove the folder unless ``keep_frames``."""
    container_of(path)  # fail before rendering, not after
    _encoder()
    folder = draw_frames()
    encode(folder, path, settings)
    if not keep_frames:
        shutil.rmtree(folder)
    return Path(path)


def progress_bar(stream) -> Callable[[Progress], None]:
    """A progress callback drawing one line on ``stream`` (a terminal's stderr)."""
    def draw(p: Progress) -> None:
        filled = int(30 * p.done / p.total)
        eta = p.remaining_seconds
        eta_text = "--:--" if eta == float("inf") else f"{int(eta) // 60}:{int(eta) % 60:02d}"
        stream.write(f"\r[{'#' * filled}{'.' * (30 - filled)}] {p.done}/{p.total} frames  "
                     f"{p.frames_per_second:.1f} fps  ETA {eta_text}")
        if p.done == p.total:
            stream.write("\n")
        stream.flush()
    return draw
