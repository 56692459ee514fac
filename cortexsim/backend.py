"""Choice and initialisation of the Taichi compute backend.

Taichi is initialised once per process.  The arch comes, in order of
precedence, from an explicit argument, the preset, or the environment variable
``CORTEXSIM_ARCH``; ``auto`` (the default) takes the first GPU backend that
works (cuda, then vulkan, then metal) and else the CPU; a Vulkan that exists
only as Mesa's software driver (no GPU device node) does not count.

Taichi itself silently falls back to the CPU when an asked-for GPU arch is
missing; cortexsim does not: asking for ``vulkan`` by name on a machine
without a Vulkan device is an error, so that a "GPU" benchmark or test can
never quietly run on the CPU.
"""

from __future__ import annotations

import os
import threading
from typing import Literal

from .errors import BackendError  # noqa: F401  (re-exported: backend.BackendError)

ArchName = Literal["auto", "cpu", "cuda", "vulkan", "metal"]
ARCH_NAMES: tuple[str, ...] = ("auto", "cpu", "cuda", "vulkan", "metal")
_GPU_ORDER = ("cuda", "vulkan", "metal")

_lock = threading.Lock()
_current: str | None = None
_reinit_hooks: list = []


def on_reinit(hook) -> None:
    """Register ``hook()`` to run when Taichi is re-initialised on another arch.

    Re-initialisation frees every Taichi ndarray and compiled kernel, so the
    kernel factories register their cache-clearing here, and the models the
    parking of their arrays in numpy.
    """
    _reinit_hooks.append(hook)


def requested_arch(arch: str | None = None) -> str:
    """The arch asked for: ``arch`` if given, else ``$CORTEXSIM_ARCH``, else ``auto``."""
    name = arch if arch is not None else os.environ.get("CORTEXSIM_ARCH", "auto")
    name = str(name).strip().lower()
    if name in ("x64", "arm64", "cpu"):
        name = "cpu"
    if name not in ARCH_NAMES:
        raise BackendError(
            f"arch: unknown backend {name!r}; allowed: {', '.join(ARCH_NAMES)}"
        )
    return name


def _ti_arch(name: str):
    import taichi as ti

    return {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "metal": ti.metal}[name]


def _arch_name(ti_arch) -> str:
    import taichi as ti

    if ti_arch in (ti.x64, ti.arm64):
        return "cpu"
    return str(ti_arch).split(".")[-1]


def is_available(name: str) -> bool:
    """Whether Taichi can run on ``name`` here, without initialising Taichi."""
    import taichi as ti

    if name == "cpu":
        return True
    try:
        # probing a missing driver logs a warning per call; keep the console clean
        ti.set_logging_level(ti.ERROR)
        return bool(ti.lang.misc.is_arch_supported(_ti_arch(name)))
    except Exception:  # pragma: no cover - depends on the driver stack
        return False
    finally:
        ti.set_logging_level(ti.WARN)


def available_archs() -> list[str]:
    """All archs that work on this machine, GPU ones first, ``cpu`` last."""
    return [a for a in _GPU_ORDER if is_available(a)] + ["cpu"]


def _has_gpu_device() -> bool:
    """Whether a hardware GPU node exists (DRM render node or NVIDIA device).

    Without one, a working Vulkan is Mesa's software rasteriser (lavapipe):
    right for testing the GPU code path, far slower than the CPU backend, so
    ``auto`` must not pick it.
    """
    import glob

    return bool(glob.glob("/dev/dri/renderD*") or glob.glob("/dev/nvidia[0-9]*")
                or os.uname().sysname == "Darwin")


def auto_arch() -> str:
    """The arch ``auto`` resolves to: cuda, then a hardware vulkan/metal, else cpu."""
    for a in _GPU_ORDER:
        if a != "cuda" and not _has_gpu_device():
            continue
        if is_available(a):
            return a
    return "cpu"


def init(arch: str | None = None, *, debug: bool = False, random_seed: int = 0) -> str:
    """Initialise Taichi once and return the arch in use (``"cpu"``, ``"vulkan"``, ...).

    A second call with a compatible request is a no-op.  A second call that
    names a *different* arch re-initialises Taichi (all Taichi ndarrays are
    freed; fitted models park theirs in numpy just before and rebuild them on
    the new arch at their next use, so models survive:
    :func:`cortexsim.models.persist.track_device_state`).
    """
    global _current
    name = requested_arch(arch)
    with _lock:
        if _current is not None and (name == "auto" or name == _current):
            return _current
        if name == "auto":
            target = auto_arch()
        else:
            if not is_available(name):
                raise BackendError(
                    f"arch: the {name!r} backend is not available on this machine "
                    f"(available: {', '.join(available_archs())}). For Vulkan without a GPU, "
                    "install Mesa's software driver: apt-get install mesa-vulkan-drivers libvulkan1"
                )
            target = name
        import taichi as ti

        if _current is not None:
            for hook in _reinit_hooks:
                hook()
        try:
            import contextlib
            import sys

            # ti.init prints "[Taichi] Starting on arch=..." to stdout: keep stdout
            # for results (JSON), the message goes to stderr
            with contextlib.redirect_stdout(sys.stderr):
                ti.init(arch=_ti_arch(target), default_fp=ti.f32, debug=debug,
                        random_seed=random_seed, offline_cache=True, log_level=ti.WARN)
        except Exception as exc:  # a broken driver: say so plainly
            raise BackendError(f"arch: could not initialise Taichi on {target!r}: {exc}") from None
        got = _arch_name(ti.lang.impl.current_cfg().arch)
        if got != target:
            raise BackendError(
                f"arch: asked for {target!r} but Taichi started on {got!r}; "
                f"available: {', '.join(available_archs())}"
            )
        _current = got
        return _current


def current_arch() -> str | None:
    """The arch Taichi runs on, or None before :func:`init`."""
    return _current


def ensure_init(arch: str | None = None) -> str:
    """Initialise with ``arch`` (or the environment's choice) if not done yet."""
    if _current is None or (arch is not None and requested_arch(arch) not in ("auto", _current)):
        return init(arch)
    return _current


def is_gpu(name: str | None = None) -> bool:
    return (name or _current) in _GPU_ORDER
