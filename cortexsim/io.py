"""Atomic writes and provenance records for every output file.

A file is written to a temporary name in its own folder and then renamed
(``os.replace`` is atomic on POSIX), so a reader or a crash never sees a
half-written file.
"""

from __future__ import annotations

import io
import json
import os
import platform
import tempfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp makes the file private (0600); give it the mode open() would have,
        # so that results are readable like any other file (e.g. on a shared cluster disk)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return p


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_savefig(fig: Any, path: str | Path, **savefig_kwargs: Any) -> Path:
    """Save a matplotlib figure atomically (rendered in memory, then written and renamed);
    the format follows the path's suffix unless ``format`` is given."""
    import io as _io

    p = Path(path)
    buf = _io.BytesIO()
    savefig_kwargs.setdefault("format", p.suffix.lstrip(".") or "png")
    fig.savefig(buf, **savefig_kwargs)
    return atomic_write_bytes(p, buf.getvalue())


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    return atomic_write_text(path, json.dumps(obj, indent=2, default=_jsonable, sort_keys=False) + "\n")


def atomic_save_npz(path: str | Path, meta: Mapping[str, Any] | None = None, **arrays: np.ndarray) -> Path:
    """Save arrays to a compressed ``.npz`` atomically.

    ``meta`` (config, seed, backend, versions...) is stored as a JSON string in
    the array ``meta`` so that each file carries its own provenance.
    """
    buf = io.BytesIO()
    payload = dict(arrays)
    if meta is not None:
        payload["meta"] = np.array(json.dumps(meta, default=_jsonable))
    np.savez_compressed(buf, **payload)
    return atomic_write_bytes(path, buf.getvalue())


def load_npz(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Load an ``.npz`` written by :func:`atomic_save_npz`: (arrays, meta)."""
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files if k != "meta"}
        meta = json.loads(str(f["meta"])) if "meta" in f.files else {}
    return arrays, meta


def versions() -> dict[str, str]:
    """Versions of cortexsim and of the libraries that shape its results."""
    from importlib import metadata

    from . import __version__

    out = {"cortexsim": __version__, "python": platform.python_version(),
           "platform": platform.platform()}
    for pkg in ("taichi", "numpy", "scipy", "mujoco"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return out
