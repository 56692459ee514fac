"""Atomic writes and provenance records for every output file.

A file is written to a temporary name in its own folder and then renamed
(``os.replace`` is atomic on POSIX), so a reader or a crash never sees a
half-written file.  A write the system refuses (full disk, read-only folder,
no permission) raises :class:`OutputError`, one line naming the path and the
reason, after removing its temporary file; the file it was to replace is
untouched.  A hard kill can leave a temporary behind: :func:`remove_stale_temps`.
:func:`folder_lock` keeps a second process from writing the same folder.
"""

from __future__ import annotations

import io
import json
import os
import platform
import re
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, BinaryIO, Iterator, Mapping

import numpy as np

from .errors import CortexsimError

try:
    import fcntl
except ImportError:  # Windows: no advisory locks, folder_lock only creates its file
    fcntl = None

# mkstemp's names: "." + the file's name + "." + 8 random characters + ".tmp"
_TEMP_NAME = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")
LOCK_NAME = ".cortexsim.lock"
_held: set[str] = set()  # folders this process holds the lock of (folder_lock is re-entrant)


class OutputError(CortexsimError):
    """An output file could not be written (disk full, read-only folder, ...).

    ``path`` is the file (or folder) that was to be written, ``reason`` the
    system's words for why not (``os.strerror``), ``errno`` its number, and
    ``note`` what is still safe and how to go on (added by the caller that
    knows, e.g. the runner: which checkpoint is intact).
    """

    def __init__(self, path: str | Path, reason: str, note: str = "", errno: int | None = None):
        self.path, self.reason, self.note, self.errno = Path(path), reason, note, errno
        super().__init__(f"cannot write {path}: {reason}" + (f"; {note}" if note else ""))

    def noted(self, note: str) -> "OutputError":
        """The same error with ``note`` (what is intact, how to continue) in its message."""
        return OutputError(self.path, self.reason, note, self.errno)


def _output_error(path: Path, exc: OSError) -> OutputError:
    return OutputError(path, exc.strerror or str(exc), errno=exc.errno)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def make_dir(path: str | Path) -> Path:
    """``mkdir -p path``; a refusal is an :class:`OutputError` naming the folder."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except FileExistsError:  # errno's "File exists" would not say what is in the way
        raise OutputError(p, "a file stands where this folder should be") from None
    except OSError as exc:
        raise _output_error(p, exc) from exc
    return p


def write_synced(fh: BinaryIO, data: bytes) -> None:
    """Write ``data`` to the open temporary ``fh`` and force it to disk.

    The one place where output bytes meet the disk, so that a test can make
    it fail as a full disk would (``ENOSPC`` arrives at write, flush or fsync).
    """
    fh.write(data)
    fh.flush()
    os.fsync(fh.fileno())


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path.

    Raises :class:`OutputError` when the system refuses; ``path`` then still
    holds what it held before and no temporary file is left.
    """
    p = Path(path)
    make_dir(p.parent)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
        with os.fdopen(fd, "wb") as fh:
            write_synced(fh, data)
        # mkstemp makes the file private (0600); give it the mode open() would have,
        # so that results are readable like any other file (e.g. on a shared cluster disk)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException as exc:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:  # already gone, or the folder refuses even that
                pass
        if isinstance(exc, OSError):
            raise _output_error(p, exc) from exc
        raise
    return p


def remove_stale_temps(folder: str | Path) -> int:
    """Remove the temporary files that a hard kill left in ``folder`` mid-write; return how many.

    Only names of the form this module gives its temporaries are touched; a
    folder that cannot be read or cleaned is left as it is (the next write
    will report it).
    """
    n = 0
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return 0
    for p in entries:
        if _TEMP_NAME.match(p.name) and p.is_file():
            try:
                p.unlink()
                n += 1
            except OSError:
                pass
    return n


class FolderBusy(CortexsimError):
    """Another live process holds the folder's lock (it is training or sweeping there)."""


@contextmanager
def folder_lock(folder: str | Path, wait_s: float = 0.0) -> Iterator[None]:
    """Hold ``folder``'s lock file (:data:`LOCK_NAME`) for the duration: one writer at a time.

    The kernel drops an ``flock`` when its holder dies, SIGKILL included, so a
    killed run never blocks its resume, while a live one is waited for up to
    ``wait_s`` seconds and then refused with :class:`FolderBusy`.  (A Ray worker
    goes on for seconds after its sweep's driver was killed: without the lock
    it would write into the run that the rerun sweep resumes.)  Re-entrant
    within a process.
    """
    folder = make_dir(folder)
    key = str(folder.resolve())
    if key in _held:
        yield
        return
    path = folder / LOCK_NAME
    try:
        # read-only is enough for flock, and keeps an existing lock file usable by anyone who
        # may write the folder (and a file system remountable read-only under a live run)
        fd = os.open(path, os.O_RDONLY | os.O_CREAT, 0o666)
    except OSError as exc:
        raise _output_error(path, exc) from exc
    try:
        deadline = time.monotonic() + wait_s
        while fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise FolderBusy(f"{folder}: another process is writing in this folder (waited "
                                     f"{wait_s:g} s); let it finish or stop it, then try again") from None
                time.sleep(0.1)
            except OSError:  # a file system without locks (some network mounts): go on unguarded
                break
        _held.add(key)
        try:
            yield
        finally:
            _held.discard(key)
    finally:
        os.close(fd)  # releases the flock


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write_bytes`)."""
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


def json_default(obj: Any) -> Any:
    """``json.dumps(default=...)`` for numpy scalars and arrays and paths: what outputs record."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically (numpy values and paths allowed)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, default=json_default, sort_keys=False) + "\n")


def atomic_save_npz(path: str | Path, meta: Mapping[str, Any] | None = None, **arrays: np.ndarray) -> Path:
    """Save arrays to a compressed ``.npz`` atomically.

    ``meta`` (config, seed, backend, versions...) is stored as a JSON string in
    the array ``meta`` so that each file carries its own provenance.
    """
    buf = io.BytesIO()
    payload = dict(arrays)
    if meta is not None:
        payload["meta"] = np.array(json.dumps(meta, default=json_default))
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
