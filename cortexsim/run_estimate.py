"""How long a run would take on this machine, measured before it goes on.

``cortexsim run`` of a large preset on a CPU (``scenes/gpu_large_sheet.toml``,
a 1024 x 1024 sheet) would otherwise only show its slowness after minutes.
The run's first steps are trained in growing chunks (8, then 16, 32, ...)
until about a second of training has been timed; the first chunk, which
compiles the kernels, is not timed.  These are steps of the run itself (the
block-seeded stream makes chunking change nothing), so the probe costs no
extra work.  The estimate is the remaining steps over the measured rate.
"""

from __future__ import annotations

import time
from typing import Any

#: Steps of the untimed first chunk (compiles the kernels).
FIRST_CHUNK = 8
#: Timed seconds the probe aims at.
PROBE_SECONDS = 1.0
#: Estimates above this many seconds also name the GPU as the way to run the preset.
GPU_ADVICE_S = 3600.0
#: Runs expected to finish sooner than this are not announced (the estimate still goes to
#: run.json): a line saying "about 2 s" before a short run, or before its error message, is noise.
ANNOUNCE_MIN_S = 60.0


def format_duration(seconds: float) -> str:
    """``seconds`` as ``"42 s"``, ``"12 min"``, ``"3.4 h"`` or ``"2.1 days"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def probe_rate(model: Any, source: Any, max_steps: int, budget_s: float = PROBE_SECONDS) -> dict[str, Any] | None:
    """Train at most ``max_steps`` steps of ``model`` and time them: {"steps_per_s", "timed_steps",
    "steps"}; None when there are too few steps to time (the model is then unchanged)."""
    if max_steps < 3 * FIRST_CHUNK:
        return None
    model.train_steps(source, FIRST_CHUNK)
    done, chunk, timed, seconds = FIRST_CHUNK, FIRST_CHUNK, 0, 0.0
    while done + chunk <= max_steps and seconds < budget_s:
        t = time.perf_counter()
        model.train_steps(source, chunk)
        seconds += time.perf_counter() - t
        timed += chunk
        done += chunk
        chunk *= 2
    if timed == 0 or seconds <= 0:
        return {"steps_per_s": None, "timed_steps": 0, "steps": done}
    return {"steps_per_s": timed / seconds, "timed_steps": timed, "steps": done}


def estimate_message(name: str, remaining: int, probe: dict[str, Any], arch: str) -> str:
    """One line: the remaining steps, the measured rate and the time they take."""
    rate = probe["steps_per_s"]
    eta = remaining / rate
    line = (f"{name}: {remaining:,} steps to go at {rate:,.0f} steps/s (measured on {arch} over "
            f"{probe['timed_steps']:,} steps) take about {format_duration(eta)}")
    if eta > GPU_ADVICE_S and arch == "cpu":
        line += "; this size needs a GPU (arch = \"cuda\" or \"vulkan\"; README: which sizes fit 2 cores)"
    return line
