"""The sweep engine: a grid of runs as Ray tasks, one results table, resumable.

Sweep folder layout::

    sweep.json        base preset, parameter axes, seeds, task, table format, versions
    results.csv       one row per grid point (or results.parquet), rewritten
                      atomically after every finished task
    runs/<key>/       each point's run folder (see cortexsim.runner)
    .cortexsim.lock   locked while a driver runs the sweep (one at a time)

Resuming (running the same sweep into the same folder again) reruns only the
points whose row is missing or ``failed``; a point whose run folder is
complete but has no row (the driver died in between) is only measured.  A
failed task's row keeps its error text, so a failure is never dropped silently.
A driver killed hard (SIGKILL) loses only the rows of points finished since the
table was last written, and those points' runs are complete, so rerunning only
measures them; points that were running resume from their checkpoints.  A
write the system refuses (full disk, read-only folder) stops the sweep with one
line naming the file (:class:`cortexsim.io.OutputError`).
"""

from __future__ import annotations

import importlib
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from ..errors import ConfigError
from ..io import OutputError, atomic_write_json, folder_lock, make_dir, remove_stale_temps, versions
from .cluster import ray_cluster
from .grid import ParamAxis, SweepPoint, grid_points
from .table import FORMATS, read_table, table_path, write_table
from .task import FAIL_ENV, TaskFn, guarded, run_preset_point

GPU_ARCHS = ("cuda", "vulkan", "metal")


@dataclass
class SweepResult:
    """What :func:`run_sweep` did: the table's ``rows`` (grid order), how many
    tasks it ran this time (``n_ran``) and how many points are ``failed``."""

    sweep_dir: Path
    table: Path
    rows: list[dict[str, Any]]
    n_ran: int
    failed: list[dict[str, Any]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed and all(r.get("status") == "complete" for r in self.rows)


def _task_name(fn: Callable) -> str:
    return f"{fn.__module__}:{fn.__qualname__}"


def _import_task(name: Any) -> TaskFn:
    mod, _, attr = name.partition(":") if isinstance(name, str) else ("", "", "")
    # sweep.json is data: import only the sweep tasks cortexsim ships, never a module a file names
    if not mod.startswith("cortexsim.") or not attr.isidentifier():
        raise ConfigError("sweep.json: task", f"must name a cortexsim task (module:function), got {name!r}")
    try:
        fn = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError):
        raise ConfigError("sweep.json: task", f"no such task: {name!r}") from None
    if not callable(fn):
        raise ConfigError("sweep.json: task", f"{name!r} is not a function")
    return fn


def read_manifest(path: Path) -> dict[str, Any]:
    """A sweep folder's sweep.json, checked: one clear error for a damaged or foreign file."""
    import json

    try:
        m = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(str(path), f"is not a readable sweep manifest ({type(exc).__name__}); "
                                     "start the sweep again in a new folder") from None
    missing = [k for k in ("base_config", "axes", "seeds", "task", "table") if not isinstance(m, dict) or k not in m]
    if missing:
        raise ConfigError(str(path), f"is not a sweep manifest (missing {', '.join(missing)})")
    if not isinstance(m["base_config"], dict) or not isinstance(m["axes"], list):
        raise ConfigError(str(path), "is not a sweep manifest (base_config must be a table, axes a list)")
    return m


def _seeds(seeds: int | Sequence[int], base: int) -> list[int]:
    if isinstance(seeds, int):
        if seeds < 1:
            raise ConfigError("--seeds", f"must be an integer >= 1, got {seeds}")
        return [base + i for i in range(seeds)]
    if not isinstance(seeds, (list, tuple)) or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise ConfigError("--seeds", f"must be an integer >= 1 or a list of integers, got {seeds!r}")
    out = list(seeds)
    if not out or len(set(out)) != len(out) or min(out) < 0:
        raise ConfigError("--seeds", f"must be distinct integers >= 0, got {list(seeds)}")
    return out


def _failing_keys(points: Sequence[SweepPoint]) -> set[str]:
    """Keys selected by the CORTEXSIM_SWEEP_FAIL test hook (substrings separated by ';')."""
    pats = [p for p in os.environ.get(FAIL_ENV, "").split(";") if p]
    return {pt.key for pt in points if any(p in pt.key for p in pats)}


def write_manifest(sweep_dir: Path, manifest: dict[str, Any]) -> None:
    """Write sweep.json, or check that the one already there describes the same sweep (resume, not mix)."""
    path = sweep_dir / "sweep.json"
    if path.is_file():
        old = read_manifest(path)
        for k in ("base_config", "axes", "seeds", "task", "table"):
            if old.get(k) != manifest[k]:
                raise ConfigError("--out", f"{sweep_dir} holds a different sweep ({k} differs); "
                                  "use a new folder, or rerun the original command to resume it")
        return
    atomic_write_json(path, manifest)


def _resources(cfg: dict[str, Any], arch: str | None, cluster: dict[str, float],
               gpus_per_task: float) -> tuple[str, float]:
    """(arch the tasks use, num_gpus each asks Ray for).

    A GPU arch asks for ``gpus_per_task``; ``auto`` becomes a GPU task when the
    cluster has GPUs and ``cpu`` otherwise, so that a task never takes a GPU
    Ray did not give it.
    """
    a = arch or cfg["experiment"]["arch"]
    if a in GPU_ARCHS:
        if cluster.get("GPU", 0) < gpus_per_task:
            raise ConfigError("--arch", f"{a!r} tasks need {gpus_per_task} GPU each but the Ray cluster has "
                              f"{cluster.get('GPU', 0)} GPUs; allowed here: cpu (or auto)")
        return a, gpus_per_task
    if a == "auto":
        return ("auto", gpus_per_task) if cluster.get("GPU", 0) >= gpus_per_task else ("cpu", 0.0)
    return a, 0.0


class _Progress:
    """``runs done/total`` with rich (silent when disabled)."""

    def __init__(self, enabled: bool, total: int, done: int):
        self.enabled = enabled
        if enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self.p = Progress(TextColumn("[bold]sweep runs"), BarColumn(), MofNCompleteColumn(),
                              TextColumn("{task.fields[failed]} failed"), TimeElapsedColumn())
            self.task = self.p.add_task("sweep", total=total, completed=done, failed=0)

    def __enter__(self):
        if self.enabled:
            self.p.__enter__()
        return self

    def advance(self, n_failed: int) -> None:
        if self.enabled:
            self.p.update(self.task, advance=1, failed=n_failed)

    def __exit__(self, *exc):
        if self.enabled:
            self.p.__exit__(*exc)


def run_sweep(cfg: dict[str, Any], axes: Sequence[ParamAxis], seeds: int | Sequence[int], out_dir: str | Path, *,
              address: str | None = None, num_cpus: int | None = None, arch: str | None = None,
              gpus_per_task: float = 1.0, table: str = "csv", task: TaskFn = run_preset_point,
              task_options: dict[str, Any] | None = None, progress: bool = True) -> SweepResult:
    """Run (or resume) the sweep of preset ``cfg`` over ``axes`` x ``seeds`` into ``out_dir``.

    ``seeds``: K (seeds experiment.seed, +1, ..., +K-1) or an explicit list.
    ``address``: None starts a local Ray cluster with ``num_cpus`` CPUs (all
    by default) and stops it afterwards; ``"auto"`` or ``"ray://..."`` uses an
    existing cluster (the sweep folder must then be on a file system the
    workers share).  ``arch`` overrides experiment.arch for every task.
    ``task``: see :mod:`cortexsim.sweeps.task`.
    """
    from ..presets import validate_preset

    if table not in FORMATS:
        raise ConfigError("--table", f"must be one of {', '.join(FORMATS)}, got {table!r}")
    cfg = validate_preset(cfg)
    seed_list = _seeds(seeds, cfg["experiment"]["seed"])
    points = grid_points(axes, seed_list)
    if task is run_preset_point:  # a bad value is the user's error: say so now, not in N failed tasks
        from ..presets import with_overrides

        for p in points[::len(seed_list)]:
            with_overrides(cfg, **p.as_overrides())
    sweep_dir = Path(out_dir)
    make_dir(sweep_dir)
    manifest = {"base_config": cfg, "axes": [a.to_json() for a in axes], "seeds": seed_list,
                "task": _task_name(task), "table": table, "versions": versions(),
                "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    with _intact_on_refusal(sweep_dir), folder_lock(sweep_dir):  # one driver per sweep folder
        remove_stale_temps(sweep_dir)  # half-written tables of a driver killed hard
        write_manifest(sweep_dir, manifest)
        tpath = table_path(sweep_dir, table)
        param_paths = [a.path for a in axes]

        rows = {r["key"]: r for r in read_table(tpath)}
        todo = [p for p in points if rows.get(p.key, {}).get("status") != "complete"]
        fail_keys = _failing_keys(todo)
        # keep only rows of this grid, in grid order
        def ordered() -> list[dict[str, Any]]:
            return [rows[p.key] for p in points if p.key in rows]

        failed: list[dict[str, Any]] = []
        if todo:
            with ray_cluster(address, num_cpus=num_cpus) as resources:
                import ray

                use_arch, num_gpus = _resources(cfg, arch, resources, gpus_per_task)
                remote = ray.remote(guarded).options(num_cpus=1, num_gpus=num_gpus, max_retries=1)
                refs = {}
                for p in todo:
                    opts = {**(task_options or {}), "arch": use_arch, "fail": p.key in fail_keys}
                    ref = remote.remote(task, cfg, p.as_overrides(), str(sweep_dir / "runs" / p.folder), opts)
                    refs[ref] = p
                with _Progress(progress, len(points), len(points) - len(todo)) as bar:
                    pending = list(refs)
                    while pending:
                        ready, pending = ray.wait(pending, num_returns=1)
                        p = refs[ready[0]]
                        base = {"key": p.key, **dict(p.overrides), "seed": p.seed,
                                "run_dir": str(Path("runs") / p.folder)}
                        try:
                            out = ray.get(ready[0])
                        except Exception as exc:  # the worker died or Ray failed: still a row
                            out = {"error": _error_text(exc), "traceback": ""}
                        if "row" in out:
                            row = {**base, "status": "complete", "error": "", **out["row"]}
                        else:
                            row = {**base, "status": "failed", "error": out["error"]}
                            failed.append(row)
                            _log_failure(sweep_dir, p, out)
                        rows[p.key] = row
                        write_table(tpath, ordered(), param_paths)
                        bar.advance(len(failed))
        else:
            write_table(tpath, ordered(), param_paths)
    return SweepResult(sweep_dir, tpath, ordered(), len(todo), failed)


@contextmanager
def _intact_on_refusal(sweep_dir: Path) -> Iterator[None]:
    """Turn a refused write into one line that says what is kept and how to continue."""
    try:
        yield
    except OutputError as exc:
        if (sweep_dir / "sweep.json").is_file():
            note = ("the table as last written and every finished run are intact; once the folder can be "
                    f"written, continue with: cortexsim sweep {sweep_dir}")
        else:
            note = "nothing was run yet"
        raise exc.noted(note) from exc


def _error_text(exc: BaseException) -> str:
    """A Ray-level failure (worker crash, lost node) as one line 'Type: message'."""
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0] if lines else ''}"[:500]


def _log_failure(sweep_dir: Path, p: SweepPoint, out: dict[str, Any]) -> None:
    """Keep the full traceback of a failed point in failures/<folder>.txt (the table has one line)."""
    from ..io import atomic_write_text

    atomic_write_text(sweep_dir / "failures" / f"{p.folder}.txt",
                      f"{p.key}\n{out['error']}\n\n{out.get('traceback', '')}")


def resume_sweep(sweep_dir: str | Path, **kwargs: Any) -> SweepResult:
    """Resume the sweep in ``sweep_dir`` from its sweep.json (same keywords as :func:`run_sweep`)."""
    import json

    sweep_dir = Path(sweep_dir)
    mpath = sweep_dir / "sweep.json"
    if not mpath.is_file():
        raise ConfigError(str(sweep_dir), "is not a sweep folder (no sweep.json)")
    m = read_manifest(mpath)
    kwargs.setdefault("task", _import_task(m["task"]))
    kwargs.setdefault("table", m["table"])
    try:
        axes = [ParamAxis.from_json(a) for a in m["axes"]]
    except (TypeError, ValueError, KeyError) as exc:
        raise ConfigError(f"{mpath}: axes", f"cannot be read ({type(exc).__name__}: {exc})") from None
    return run_sweep(m["base_config"], axes, m["seeds"], sweep_dir, **kwargs)
