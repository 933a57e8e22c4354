"""Writing frames to animated GIF or MP4 files.

Frames are H×W×3 ``uint8`` arrays (as :func:`walker.pictures.render.draw_frame` returns them). Every writer
goes through a temporary file next to the target and :func:`os.replace`, so a render that fails
half-way leaves no half-written file; nothing is written anywhere but the path given.

GIFs are written by ``imageio.v3`` with Pillow. With a fixed ``palette`` (the renderer passes
:data:`walker.pictures.render.PALETTE`) every frame is mapped to the same colour table without dithering,
which keeps successive frames identical where nothing moved, so Pillow's delta frames stay small.
Pillow holds a GIF's frames (indexed: one byte per pixel, 320 kB at 800×400) until the file is
closed, so a clip's memory grows with its length; MP4 frames are streamed to ffmpeg one at a time.
MP4 needs the optional ffmpeg plugin of imageio (``pip install 'walker[video]'``); it is imported
only when an ``.mp4`` is asked for.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable, Sequence
from pathlib import Path

import imageio.v3 as iio
import numpy as np
from PIL import Image

from walker.errors import ConfigError, DependencyNotInstalled
from walker.files.atomic import atomic_write

__all__ = [
    "FORMATS",
    "GIF_MIN_FRAME_MS",
    "write_animation",
    "write_gif",
    "write_mp4",
    "check_output",
    "frame_duration_ms",
]

FORMATS = (".gif", ".mp4")
"""File suffixes :func:`write_animation` can write."""

GIF_MIN_FRAME_MS = 20.0
"""Shortest GIF frame that browsers play as written (shorter ones are slowed to 100 ms)."""

_VIDEO_HINT = "pip install 'walker[video]'"
_MP4_CODEC = "libx264"
_MP4_PIXEL_FORMAT = "yuv420p"  # what browsers and players expect
_MP4_MACRO_BLOCK_PX = 16  # H.264 frame sizes should be multiples of this


def frame_duration_ms(fps: float) -> float:
    """Display time of one frame in milliseconds (imageio 2.38 takes GIF durations in ms).

    A GIF stores durations in units of 10 ms, so e.g. 8 fps (125 ms) is written as 120 ms.

    >>> frame_duration_ms(20)
    50.0
    """
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ConfigError(f"fps must be a positive number, got {fps!r}")
    return 1000.0 / fps


def _check_gif_fps(fps: float) -> None:
    if frame_duration_ms(fps) < GIF_MIN_FRAME_MS:
        raise ConfigError(f"a GIF cannot play faster than {1000 / GIF_MIN_FRAME_MS:g} fps (browsers "
                          f"show shorter frames at 100 ms), got {fps:g} fps; use a larger "
                          "--stride or write an .mp4")


def check_output(path: str | Path) -> Path:
    """Check, before any work is done, that ``path`` has a format that can be written here.

    Raises
    ------
    ConfigError
        If the suffix is not one of :data:`FORMATS`.
    DependencyNotInstalled
        For ``.mp4`` when the ffmpeg plugin of imageio is not installed.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ConfigError(f"cannot write {str(path)!r}: expected a file name ending in "
                          f"{' or '.join(FORMATS)}, got {suffix or 'no suffix'!r}")
    if suffix == ".mp4":
        _ffmpeg()
    return path


def write_animation(path: str | Path, frames: Iterable[np.ndarray], fps: float, *,
                    palette: Sequence[tuple[int, int, int]] | None = None) -> Path:
    """Write ``frames`` to ``path``, a GIF or an MP4 chosen by the suffix.

    ``palette`` is used for GIFs only (see :func:`write_gif`). Returns the path written.
    """
    path = check_output(path)
    if path.suffix.lower() == ".mp4":
        return write_mp4(path, frames, fps)
    return write_gif(path, frames, fps, palette=palette)


def write_gif(path: str | Path, frames: Iterable[np.ndarray], fps: float, *,
              palette: Sequence[tuple[int, int, int]] | None = None) -> Path:
    """Write an animated GIF that loops for ever, each frame shown ``1000 / fps`` ms.

    Parameters
    ----------
    path : str or Path
        The ``.gif`` file to write (replaced atomically; its folder is created if needed).
    frames : iterable of (H, W, 3) uint8 arrays
        At least one frame; all of the same size.
    fps : float
        Frames per second of playback.
    palette : sequence of (r, g, b), optional
        At most 256 distinct colours. Each frame is mapped to its nearest colours without
        dithering (exact for frames drawn with these colours only). By default Pillow picks an
        adaptive palette per frame.

    Returns
    -------
    Path
        ``path``.
    """
    _check_gif_fps(fps)
    duration = frame_duration_ms(fps)
    pal_image, pal_bytes = _palette(palette)
    path = Path(path)

    def indexed(frame: np.ndarray) -> np.ndarray:
        if pal_image is None:
            return frame
        return np.asarray(Image.fromarray(frame).quantize(
            palette=pal_image, dither=Image.Dither.NONE))

    def write(tmp: Path) -> int:
        n = 0
        extra = {} if pal_bytes is None else {"palette": pal_bytes}
        with iio.imopen(tmp, "w", plugin="pillow", extension=".gif") as out:
            shape = None
            for frame in frames:
                frame = _check_frame(frame, shape, n)
                shape = frame.shape
                out.write(indexed(frame), is_batch=False, duration=duration, loop=0,
                          optimize=False, **extra)
                n += 1
        return n

    _write_frames(path, write)
    return path


def write_mp4(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> Path:
    """Write an H.264 MP4 (needs the ``video`` extra: ``pip install 'walker[video]'``).

    Frames are streamed to ffmpeg one at a time. Sizes that are not multiples of 16 pixels are
    padded with white on the right and at the bottom (never rescaled, which would blur the
    one-pixel lines). Raises :class:`~walker.errors.DependencyNotInstalled` without the plugin.
    """
    frame_duration_ms(fps)  # validates fps
    _ffmpeg()
    import imageio.v2 as iio2

    path = Path(path)

    def write(tmp: Path) -> int:
        n = 0
        writer = iio2.get_writer(tmp, format="FFMPEG", mode="I", fps=float(fps), codec=_MP4_CODEC,
                                 pixelformat=_MP4_PIXEL_FORMAT, macro_block_size=1)
        try:
            shape = None
            for frame in frames:
                frame = _check_frame(frame, shape, n)
                shape = frame.shape
                writer.append_data(_pad_to_blocks(frame))
                n += 1
        finally:
            writer.close()
        return n

    _write_frames(path, write)
    return path


# --- helpers ---------------------------------------------------------------------------------------
def _ffmpeg():
    try:
        return importlib.import_module("imageio_ffmpeg")
    except ImportError as e:
        raise DependencyNotInstalled(
            f"writing .mp4 needs imageio's ffmpeg plugin, which is not installed: {_VIDEO_HINT} "
            "(or write a .gif)") from e


def _pad_to_blocks(frame: np.ndarray) -> np.ndarray:
    """Pad an (H, W, 3) frame with white up to multiples of the codec's 16-pixel blocks."""
    h, w = frame.shape[:2]
    dh, dw = -h % _MP4_MACRO_BLOCK_PX, -w % _MP4_MACRO_BLOCK_PX
    if not (dh or dw):
        return frame
    return np.pad(frame, ((0, dh), (0, dw), (0, 0)), constant_values=255)


def _palette(colours):
    if colours is None:
        return None, None
    flat: list[int] = []
    seen = set()
    for c in colours:
        c = tuple(int(v) for v in c)
        if len(c) != 3 or not all(0 <= v <= 255 for v in c):
            raise ValueError(f"palette colours must be (r, g, b) in 0..255, got {c!r}")
        if c not in seen:
            seen.add(c)
            flat.extend(c)
    n = len(seen)
    if not 1 <= n <= 256:
        raise ValueError(f"a GIF palette holds 1 to 256 distinct colours, got {n}")
    image = Image.new("P", (1, 1))
    image.putpalette(flat + flat[-3:] * (256 - n))  # pad with a repeat: never a new colour
    return image, bytes(flat)


def _check_frame(frame, shape, n: int) -> np.ndarray:
    frame = np.asarray(frame)
    if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
        raise ValueError(f"frame {n}: expected an (H, W, 3) uint8 array, got shape "
                         f"{frame.shape} and dtype {frame.dtype}")
    if shape is not None and frame.shape != shape:
        raise ValueError(f"frame {n}: size {frame.shape[:2]} differs from the first frame's "
                         f"{shape[:2]}")
    return np.ascontiguousarray(frame)


def _write_frames(path: Path, write) -> None:
    """``write(tmp)`` returns the number of frames written; zero is an error (no empty files)."""

    def checked(tmp: Path) -> int:
        n = write(tmp)
        if n == 0:
            raise ValueError(f"no frames to write to {str(path)!r}")
        return n

    atomic_write(path, checked)
