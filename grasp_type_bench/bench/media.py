"""Write recorded frames as a video (MP4 through imageio-ffmpeg, GIF through Pillow) or a PNG.

GIF and PNG need only Pillow (a dependency of the package). MP4 needs the optional ``video``
extra (``pip install "grasp-type-bench[video]"``: imageio and imageio-ffmpeg, which ships an
ffmpeg binary), checked by :func:`check_output_path` before any work starts.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from grasp_type_bench.errors import ConfigError

__all__ = ["VIDEO_SUFFIXES", "check_output_path", "write_png", "write_video"]

#: Video file suffixes :func:`write_video` writes.
VIDEO_SUFFIXES: tuple[str, ...] = (".mp4", ".gif")


def check_output_path(path: str | os.PathLike[str], kind: str) -> Path:
    """Check an output file name before the work that fills it.

    Args:
        path: The file to write.
        kind: ``"video"`` (``.mp4`` or ``.gif``) or ``"still"`` (``.png``).

    Raises:
        ConfigError: Another suffix, a missing parent directory, or MP4 without imageio-ffmpeg.
    """
    out = Path(path)
    valid = VIDEO_SUFFIXES if kind == "video" else (".png",)
    suffix = out.suffix.lower()
    if suffix not in valid:
        raise ConfigError(
            f"{kind} file {str(out)!r} must end in {' or '.join(valid)}, got {suffix or 'none'!r}"
        )
    if not out.parent.is_dir():
        raise ConfigError(f"{kind} file {str(out)!r}: directory {str(out.parent)!r} does not exist")
    if suffix == ".mp4":
        missing = [m for m in ("imageio", "imageio_ffmpeg") if importlib.util.find_spec(m) is None]
        if missing:
            raise ConfigError(
                f"writing MP4 needs {' and '.join(missing)}: pip install "
                "'grasp-type-bench[video]', or write a .gif"
            )
    return out


def write_video(path: str | os.PathLike[str], frames: Sequence[np.ndarray], fps: float) -> Path:
    """Write (H, W, 3) uint8 ``frames`` as an MP4 (H.264) or a looping GIF played at ``fps``.

    MP4 frames need an even width and height (H.264 with 4:2:0 chroma).

    Raises:
        ConfigError: No frames, a bad suffix, odd MP4 frame sizes, or MP4 without imageio-ffmpeg.
    """
    out = check_output_path(path, "video")
    if not frames:
        raise ConfigError(f"no frames to write to {str(out)!r}")
    height, width = frames[0].shape[:2]
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    if out.suffix.lower() == ".gif":
        from PIL import Image

        images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
        # GIF frame durations are whole centiseconds
        duration = max(10, round(1000.0 / fps / 10.0) * 10)
        images[0].save(
            tmp, save_all=True, append_images=images[1:], duration=duration, loop=0, optimize=False
        )
    else:
        if width % 2 or height % 2:
            raise ConfigError(f"MP4 frames need an even width and height, got {width}x{height}")
        import imageio.v2 as imageio

        # macro_block_size=1: keep the size as it is (sizes were checked to be even)
        writer: Any = imageio.get_writer(
            tmp, fps=fps, codec="libx264", macro_block_size=1, quality=7, format="FFMPEG"
        )
        with writer:
            for frame in frames:
                writer.append_data(np.asarray(frame, dtype=np.uint8))
    os.replace(tmp, out)
    return out


def write_png(path: str | os.PathLike[str], frame: np.ndarray) -> Path:
    """Write one (H, W, 3) uint8 frame as a PNG."""
    from PIL import Image

    out = check_output_path(path, "still")
    tmp = out.with_name(f".{out.stem}.tmp.png")
    Image.fromarray(np.asarray(frame, dtype=np.uint8)).save(tmp, optimize=True)
    os.replace(tmp, out)
    return out
