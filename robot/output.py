"""Robot output files: atomic writes through a temporary path, and a JSON provenance sidecar.

Atomic writes and the version record are :mod:`cortexsim.io`'s (:func:`~cortexsim.io.atomic_write_bytes`,
:func:`~cortexsim.io.atomic_write_json`, :func:`~cortexsim.io.atomic_savefig`,
:func:`~cortexsim.io.versions`).  This module adds what the robot needs beyond them:
:func:`write_atomic` for writers that need a file name (OpenCV's video and image writers), and
:func:`write_sidecar`, whose version record adds OpenCV (it decodes the camera frames) and the
OpenGL backend ``MUJOCO_GL`` (it renders them).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable

from cortexsim.io import atomic_write_json, versions


def robot_versions() -> dict[str, str]:
    """:func:`cortexsim.io.versions` plus OpenCV's version and the ``MUJOCO_GL`` backend."""
    import cv2

    return {**versions(), "opencv": cv2.__version__, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "")}


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file with ``path``'s name (so its suffix chooses the
    format), then move its bytes into place atomically (:func:`cortexsim.viz.video.write_via_temp_file`)."""
    from cortexsim.viz.video import write_via_temp_file

    return write_via_temp_file(path, write)


def write_sidecar(path: str | Path, record: dict[str, Any]) -> Path:
    """``<path>.json`` next to an output, recording how it was made (``record``, the output's
    name and :func:`robot_versions`)."""
    path = Path(path)
    full = dict(record, output=path.name, versions=robot_versions())
    return atomic_write_json(path.with_name(path.name + ".json"), full)
