"""Writing results atomically: into a temporary file beside the destination,
then renamed over it, so that a crash or a full disk never leaves a
half-written image where a good one was."""

from __future__ import annotations

import glob
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import ConfigError, OutputError

_IMAGE_SUFFIXES = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".tif": "TIFF", ".tiff": "TIFF",
                   ".bmp": "BMP", ".webp": "WEBP"}


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path in the destination's folder; when the block
    finishes without an error, rename it to ``path``, otherwise delete it."""
    destination = Path(path)
    folder = check_destination(destination)
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{destination.name}.", suffix=".part", dir=folder)
    except OSError as exc:
        raise OutputError(f"cannot write in {folder} ({exc.strerror})", where=str(destination),
                          hint="check the folder's permissions and free space") from None
    os.close(handle)
    started = os.stat(temporary).st_mtime
    try:
        yield Path(temporary)
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes it private; give it a normal file's mode
        os.replace(temporary, destination)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    remove_stale_parts(destination, before=started)


def remove_stale_parts(destination: str | Path, *, before: float) -> list[Path]:
    """Delete the temporary files of earlier writes of ``destination`` that
    never finished (a killed process leaves its ``.NAME.*.part``): those
    last changed before ``before`` (a time from ``os.stat``), so a write
    still in progress, which keeps its file changing, is left alone.
    Returns what was removed."""
    destination = Path(destination)
    removed = []
    for part in destination.parent.glob(f".{glob.escape(destination.name)}.*.part"):
        try:
            if part.is_file() and part.stat().st_mtime < before:
                part.unlink()
                removed.append(part)
        except OSError:
            pass  # gone already, or not ours to remove: it is only litter
    return removed


def check_destination(path: str | Path) -> Path:
    """Refuse, before any work, a destination that cannot be written as a
    file: one that is a folder, or whose folder does not exist. Returns the
    folder."""
    destination = Path(path)
    folder = destination.parent if str(destination.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"folder {folder} does not exist", where=str(destination),
                          hint="create the folder first or write somewhere else")
    if destination.is_dir():
        raise OutputError("the destination is a folder", where=str(destination),
                          hint="name a file to write, such as " + str(destination / "out.png"))
    return folder


def write_bytes(path: str | Path, payload: bytes) -> Path:
    """Write ``payload`` to ``path`` atomically (an image encoded elsewhere: a render farm's frame)."""
    destination = Path(path)
    with atomic_path(destination) as temporary:
        try:
            temporary.write_bytes(payload)
        except OSError as exc:
            raise OutputError(f"could not write ({exc})", where=str(destination),
                              hint="check free space and permissions") from None
    return destination


def png_bytes(image: np.ndarray) -> bytes:
    """An (rows, columns[, 3 or 4]) uint8 image as the PNG ``write_image`` writes (the same bytes)."""
    import io

    from PIL import Image
    buffer = io.BytesIO()
    Image.fromarray(np.asarray(image)).save(buffer, format="PNG")
    return buffer.getvalue()


def write_image(path: str | Path, image: np.ndarray) -> Path:
    """Write an (rows, columns[, 3 or 4]) uint8 image, top row first, atomically.
    The suffix picks the format (PNG, JPEG, TIFF, BMP, WebP)."""
    from PIL import Image

    destination = Path(path)
    fmt = _IMAGE_SUFFIXES.get(destination.suffix.lower())
    if fmt is None:
        raise ConfigError(f"cannot tell an image format from the suffix {destination.suffix!r}",
                          where=str(destination), hint="use one of " + ", ".join(sorted(_IMAGE_SUFFIXES)))
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3):
        raise ConfigError(f"an image to write must be uint8 (rows, columns[, channels]), got "
                          f"{image.dtype} {image.shape}")
    picture = Image.fromarray(image)
    if fmt == "JPEG" and picture.mode == "RGBA":
        picture = picture.convert("RGB")
    with atomic_path(destination) as temporary:
        try:
            picture.save(temporary, format=fmt)
        except OSError as exc:
            raise OutputError(f"could not write the image ({exc})", where=str(destination),
                              hint="check free space and permissions") from None
    return destination


def contact_sheet(images: list[np.ndarray], labels: list[str], columns: int = 3) -> np.ndarray:
    """Frames of one size tiled in rows of ``columns`` (RGB or RGBA uint8; the sheet is RGB), each
    with its label in its lower left corner on a dark band: a demo's moments at a glance."""
    from PIL import Image, ImageDraw
    if not images or len(images) != len(labels) or columns < 1:
        raise ConfigError(f"a contact sheet needs frames, one label each and columns >= 1: got {len(images)} "
                          f"frames, {len(labels)} labels, {columns} columns")
    shapes = {image.shape[:2] for image in images}
    if len(shapes) != 1:
        raise ConfigError(f"a contact sheet's frames must share one size, got {sorted(shapes)}")
    rows, width = -(-len(images) // columns), min(columns, len(images))
    height, across = shapes.pop()
    sheet = Image.new("RGB", (width * across, rows * height))
    for k, (image, label) in enumerate(zip(images, labels)):
        tile = Image.fromarray(np.ascontiguousarray(image[..., :3]))
        draw = ImageDraw.Draw(tile)
        band = max(12, height // 12)
        draw.rectangle((0, height - band, 8 + 7 * len(label), height), fill=(0, 0, 0))
        draw.text((4, height - band + (band - 10) // 2), label, fill=(235, 235, 235))
        sheet.paste(tile, ((k % columns) * across, (k // columns) * height))
    return np.asarray(sheet)
