"""Atomic output files with a JSON provenance sidecar (preset, seed, versions)."""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable


def versions() -> dict[str, str]:
    import cv2
    import mujoco
    import numpy

    return {"python": sys.version.split()[0], "platform": platform.platform(), "mujoco": mujoco.__version__,
            "opencv": cv2.__version__, "numpy": numpy.__version__,
            "MUJOCO_GL": os.environ.get("MUJOCO_GL", "")}


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then ``os.replace`` it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_sidecar(path: str | Path, record: dict[str, Any]) -> Path:
    """``<path>.json`` next to an output, recording how it was made."""
    path = Path(path)
    full = dict(record, output=path.name, versions=versions())
    side = path.with_name(path.name + ".json")
    return write_atomic(side, lambda tmp: tmp.write_text(json.dumps(full, indent=2, default=str) + "\n"))
