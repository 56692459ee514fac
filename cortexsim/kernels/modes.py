"""Choice of kernel execution mode (serial chunks vs. parallel steps)."""

from __future__ import annotations

from ..backend import current_arch, is_gpu
from ..errors import ConfigError

MODES = ("auto", "serial", "parallel", "dual")


def resolve_mode(mode: str, n_units: int, dual: bool = False) -> str:
    """Return ``"serial"``, ``"parallel"`` or ``"dual"`` for ``mode`` on the current arch.

    ``dual`` (two CPU threads on one map, exact: :mod:`.two_core`) is asked
    for by name only, and only where the caller says its kernel has it
    (``dual=True``) and on the CPU.

    ``auto`` takes ``parallel`` on a GPU (a GPU thread is slow alone) and
    ``serial`` on the CPU: measured on 2 cores (benchmarks/bench_som.py), one
    thread running whole chunks beat the per-step parallel offloads from
    64x64 up to 256x256, because each parallel loop costs ~20-40 us of
    thread-pool dispatch while the serial BMU scan of 65,536 5-D units takes
    ~150 us.
    """
    if mode not in MODES:
        raise ConfigError("kernel_mode", f"must be one of {', '.join(MODES)}, got {mode!r}")
    if mode == "dual":
        if not dual:
            raise ConfigError("kernel_mode", "'dual' (two CPU threads per map) exists for the online SOM's "
                                             "default rule, the elastic net and the neural gas without the "
                                             "competitive Hebbian rule; use auto, serial or parallel")
        if is_gpu(current_arch()):
            raise ConfigError("kernel_mode", "'dual' runs two CPU threads; on a GPU use auto or parallel")
    if mode != "auto":
        return mode
    return "parallel" if is_gpu(current_arch()) else "serial"
