"""Writing frames as a file: PNG images, GIF animations, MP4/AVI videos (OpenCV, Pillow).

Shared by every film the project makes (``cortexsim animate``, ``cortexsim robot demo``):
frames are (H, W, 3) uint8 RGB arrays.  GIFs go through Pillow (which matplotlib
requires) with one palette for all frames; videos through OpenCV's ``VideoWriter``
(``mp4v`` for .mp4, ``MJPG`` for .avi), which needs a file name, so they are written to
a temporary file of the same name and then moved into place atomically
(:func:`write_via_temp_file`).  A codec OpenCV lacks is a one-line
:class:`~cortexsim.errors.ConfigError` on ``--out``, and nothing is written.
"""

from __future__ import annotations

import io
import tempfile
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from cortexsim.errors import ConfigError, CortexsimError
from cortexsim.io import atomic_write_bytes

#: output suffix -> fourcc of the OpenCV codec that writes it
VIDEO_CODECS = {".mp4": "mp4v", ".avi": "MJPG"}
#: suffixes of files that hold several frames -> what they are
FRAME_FORMATS = {".gif": "animation", ".mp4": "video", ".avi": "video"}


def frame_format(path: str | Path, option: str = "--out") -> str:
    """What ``path``'s suffix asks for (:data:`FRAME_FORMATS`), or a ConfigError naming the choices."""
    suffix = Path(path).suffix.lower()
    if suffix not in FRAME_FORMATS:
        raise ConfigError(option, f"use .gif (animation) or .mp4/.avi (video); got {Path(path).name!r}")
    return FRAME_FORMATS[suffix]


def write_via_temp_file(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file with ``path``'s name (so its suffix chooses the
    format), then move its bytes into place atomically (:func:`cortexsim.io.atomic_write_bytes`)."""
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix="cortexsim-") as tmp_dir:
        tmp = Path(tmp_dir) / path.name
        write(tmp)
        return atomic_write_bytes(path, tmp.read_bytes())


def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of one RGB image."""
    import cv2

    ok, buf = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR))
    if not ok:
        raise CortexsimError("OpenCV could not encode the PNG image")
    return buf.tobytes()


def encode_gif(frames: Sequence[np.ndarray], fps: float, option: str = "--out") -> bytes:
    """GIF bytes of ``frames`` at ``fps`` (looping), one palette for all frames."""
    try:
        from PIL import Image
    except ImportError:  # Pillow comes with matplotlib; a stripped install may lack it
        raise ConfigError(option, "writing a .gif needs Pillow (pip install pillow); use .mp4") from None
    # One palette (from the first and the last frame): a static background then keeps its
    # colours from frame to frame, and the GIF stores only the changed rectangles.
    sample = Image.fromarray(np.vstack([frames[0], frames[-1]]))
    palette = sample.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(20, int(round(1000.0 / fps))), loop=0)
    return buf.getvalue()


def check_video_codec(path: str | Path, size: tuple[int, int], fps: float, option: str = "--out") -> None:
    """Refuse, before any frame is drawn, a video suffix whose codec this OpenCV lacks: open
    a writer of ``size`` (width, height) on a temporary file of the same suffix."""
    import cv2

    suffix = Path(path).suffix.lower()
    if suffix not in VIDEO_CODECS:
        return
    with tempfile.TemporaryDirectory(prefix="cortexsim-") as tmp_dir:
        writer = cv2.VideoWriter(str(Path(tmp_dir) / f"probe{suffix}"), cv2.VideoWriter_fourcc(*VIDEO_CODECS[suffix]),
                                 float(fps), size)
        ok = writer.isOpened()
        if ok:
            writer.release()
    if not ok:
        raise ConfigError(option, f"OpenCV cannot encode {suffix} ({VIDEO_CODECS[suffix]}) on this "
                                  "system (codec missing); use --out NAME.gif")


def write_video_file(path: Path, frames: Sequence[np.ndarray], fps: float, option: str = "--out") -> None:
    """Write ``frames`` to ``path`` (not atomically) with the codec of its suffix (:data:`VIDEO_CODECS`)."""
    import cv2

    suffix = path.suffix.lower()
    h, w = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*VIDEO_CODECS[suffix]), float(fps), (w, h))
    if not writer.isOpened():
        raise ConfigError(option, f"OpenCV cannot encode {suffix} ({VIDEO_CODECS[suffix]}) on this "
                                  "system (codec missing); use --out NAME.gif")
    try:
        for f in frames:
            writer.write(cv2.cvtColor(np.ascontiguousarray(f), cv2.COLOR_RGB2BGR))
    finally:
        writer.release()


def write_frames(path: str | Path, frames: Sequence[np.ndarray], fps: float, option: str = "--out") -> int:
    """Write ``frames`` as a GIF or a video by ``path``'s suffix, atomically; returns the frame count."""
    path = Path(path)
    kind = frame_format(path, option)
    if not frames:
        raise CortexsimError("nothing to write: no frame was made")
    if kind == "animation":
        atomic_write_bytes(path, encode_gif(frames, fps, option))
    else:
        write_via_temp_file(path, lambda tmp: write_video_file(tmp, frames, fps, option))
    return len(frames)
