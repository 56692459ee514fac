"""What one Ray task of a sweep does: run (or finish) one grid point and measure it.

A task function has the signature ``task(base_cfg, overrides, run_dir, options) -> dict``
and returns the order-parameter columns of the point's table row.  It runs in
a Ray worker process, so it initialises Taichi itself (``ensure_init`` inside
``start_run``).  :func:`run_preset_point` is the default; experiments that need
more than a preset (e.g. the hysteresis protocol of
:mod:`cortexsim.sweeps.protocols`) supply their own with the same signature.

Test hook: when ``options["fail"]`` is true the task raises
:class:`InjectedFailure` before doing anything.  The engine sets it for points
whose key contains one of the ``;``-separated substrings of the environment
variable ``CORTEXSIM_SWEEP_FAIL`` (read by the driver, so it works on any cluster).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

TaskFn = Callable[[dict, dict, str, dict], dict]
FAIL_ENV = "CORTEXSIM_SWEEP_FAIL"
# How long a task waits for another process still writing its run folder: a
# worker of a sweep whose driver was killed goes on for a few seconds.
LOCK_WAIT_S = 120.0


class InjectedFailure(RuntimeError):
    """Raised by a task on purpose (the ``CORTEXSIM_SWEEP_FAIL`` test hook)."""


def guarded(task: TaskFn, base_cfg: dict, overrides: dict, run_dir: str, options: dict) -> dict:
    """Run ``task`` in the worker and turn any exception into data.

    Exceptions with custom constructors (e.g. ``ConfigError(field, message)``)
    do not survive Ray's pickling back to the driver, so the worker returns
    ``{"error": "Type: message", "traceback": ...}`` instead of raising.
    """
    import traceback

    try:
        row = task(base_cfg, overrides, run_dir, options)
        return {"row": {**row, "gpu_ids": _ray_gpu_ids()}}
    except Exception as exc:  # reported in the table, never dropped
        return {"error": f"{type(exc).__name__}: {exc}"[:500], "traceback": traceback.format_exc()[-4000:]}


def _ray_gpu_ids() -> str:
    """The GPUs Ray gave this task ("" for a CPU task or outside Ray): provenance, and
    the proof that a GPU task asked for them."""
    try:
        import ray

        return ",".join(str(g) for g in ray.get_gpu_ids()) if ray.is_initialized() else ""
    except Exception:  # not in a Ray worker
        return ""


def run_status(run_dir: Path) -> str | None:
    """The ``status`` of a run folder's run.json (None when there is none)."""
    p = Path(run_dir) / "run.json"
    if not p.is_file():
        return None
    try:
        return json.loads(p.read_text()).get("status")
    except json.JSONDecodeError:
        return None


def run_preset_point(base_cfg: dict[str, Any], overrides: dict[str, Any], run_dir: str,
                     options: dict[str, Any]) -> dict[str, Any]:
    """Run the preset with ``overrides`` into ``run_dir`` and return its order parameters.

    A complete run folder (the driver died after the task finished) is only
    measured; an unfinished one is resumed from its checkpoint (from the start
    without one).  ``options``: ``arch`` (overrides experiment.arch),
    ``late_fraction`` (of training averaged over), ``fail`` (test hook).
    """
    if options.get("fail"):
        raise InjectedFailure(f"{FAIL_ENV} asked this point to fail")
    from ..io import folder_lock, remove_stale_temps
    from ..presets import with_overrides
    from ..runner import resume_run, start_run
    from .measure import measure_run

    changes = dict(overrides)
    if options.get("arch"):
        changes["experiment.arch"] = options["arch"]
    cfg = with_overrides(base_cfg, **changes)
    rd = Path(run_dir)
    # the status is read under the lock: an orphaned worker may finish this run meanwhile
    with folder_lock(rd, LOCK_WAIT_S):
        if run_status(rd) != "complete":
            if (rd / "config.toml").is_file():
                resume_run(rd, progress=False, arch=options.get("arch"))
            else:  # killed before its config was written: nothing to keep but temporaries
                remove_stale_temps(rd)
                start_run(cfg, rd, progress=False)
    return measure_run(rd, options.get("late_fraction", 0.5))
