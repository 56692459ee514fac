"""Run a cortical-map preset into a run folder, with checkpoints and resume.

Run folder layout (also in README.md, "The main job"):

    config.toml         the preset as run (validated, defaults filled, overrides applied)
    run.json            seed, arch, versions, status, step reached, timings
    metrics.csv         step, sigma, epsilon, quantization_error, topographic_error, elapsed_s
    checkpoint.npz      latest model state (weights, step, seed, metrics so far)
    snapshots/weights_<step>.npz   periodic weights (H, W, D)
    weights.npz         final weights (H, W, D) with provenance in its `meta`
    map.png             orientation preference (colour), selectivity (brightness), OD borders

A GCAL run (``experiment.model = "gcal"``, :mod:`cortexsim.gcal_run`) writes the same
files, with its own metrics columns (step, mean_activity, mean_threshold, selectivity,
rho, elapsed_s), snapshots of its map measured with sine gratings (preference,
selectivity, threshold), its afferent fields in weights.npz, and orientation_map.npz.
    .cortexsim.lock     locked while a process trains here (cortexsim.io.folder_lock)

Every file is written atomically; an interrupted run loses at most the steps
since its last checkpoint, and Ctrl-C writes one before exiting.  A hard kill
(SIGKILL, power loss) loses the same and no more: the stimuli of a step depend
only on the seed and the step, so resuming from the checkpoint gives the same
weights, bit for bit, as a run that went through.  A write the system refuses
(full disk, read-only folder) stops the run with one line that names the file
and the checkpoint still intact (:class:`cortexsim.io.OutputError`).
"""

from __future__ import annotations

import csv
import io
import signal
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import tomli_w

from .backend import ensure_init
from .errors import ConfigError, CortexsimError
from .features.cortical import CorticalFeatures
from .io import (LOCK_NAME, OutputError, atomic_save_npz, atomic_write_json, atomic_write_text, folder_lock,
                 load_npz, remove_stale_temps, versions)
from .presets import load_preset, validate_preset

METRIC_FIELDS = ("step", "sigma", "epsilon", "quantization_error", "topographic_error", "elapsed_s")


class RunInterrupted(CortexsimError):
    """Training stopped early (Ctrl-C); a checkpoint was written."""

    def __init__(self, run_dir: Path, step: int):
        self.run_dir, self.step = run_dir, step
        super().__init__(f"interrupted at step {step}; checkpoint written. Continue with: cortexsim resume {run_dir}")


def build_source(cfg: dict[str, Any]):
    """The stimulus source a preset's [features] table describes."""
    if cfg["experiment"]["model"] == "gcal":
        from .gcal_run import build_gcal_source

        return build_gcal_source(cfg)
    f = cfg["features"]
    if f["kind"] == "images":
        from .features.images import ImageFeatures

        return ImageFeatures(images=tuple(f["images"]), extent=tuple(f["extent"]), gain=f["gain"],
                             periodic=f["periodic"], sigma_d=f["sigma_d"], window=f["window"],
                             stride=f["stride"])
    q = f["q"] if isinstance(f["q"], float) else tuple(f["q"])
    return CorticalFeatures(extent=tuple(f["extent"]), periodic=f["periodic"], q=q, z=f["z"],
                            z_mode=f["z_mode"])


def build_model(cfg: dict[str, Any]):
    """The model a preset describes (not yet fitted)."""
    from .models import SOM, ElasticNet

    e, s, t = cfg["experiment"], cfg["sheet"], cfg["train"]
    if e["model"] == "gcal":
        from .gcal_run import build_gcal_model

        return build_gcal_model(cfg)
    common = dict(shape=tuple(s["shape"]), topology=s["topology"], init=s["init"], n_steps=t["n_steps"],
                  random_state=e["seed"], arch=e["arch"], kernel_mode=t["kernel_mode"])
    if e["model"] == "som":
        return SOM(sigma=t["sigma"], epsilon=t["epsilon"], truncate=t["truncate"], **common)
    en = cfg["elastic_net"]
    return ElasticNet(k_width=en["k_width"], alpha=en["alpha"], beta=en["beta"], **common)


@contextmanager
def _sigint_flag() -> Iterator[Callable[[], bool]]:
    """Turn the first Ctrl-C into a flag checked between chunks (a second one kills)."""
    hit = {"n": 0}

    def handler(signum, frame):
        hit["n"] += 1
        if hit["n"] > 1:
            raise KeyboardInterrupt
    try:
        old = signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread: no handler, no flag
        yield lambda: False
        return
    try:
        yield lambda: hit["n"] > 0
    finally:
        signal.signal(signal.SIGINT, old)


class _Progress:
    """Progress line (steps, rate, ETA) with rich; silent when disabled."""

    def __init__(self, enabled: bool, total: int, start: int, label: str):
        self.enabled = enabled
        if enabled:
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)

            self.p = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                              TextColumn("{task.fields[rate]:>9} steps/s"), TimeElapsedColumn(),
                              TextColumn("ETA"), TimeRemainingColumn())
            self.task = self.p.add_task(label, total=total, completed=start, rate="-")
            self.t0, self.s0 = time.perf_counter(), start

    def __enter__(self):
        if self.enabled:
            self.p.__enter__()
        return self

    def update(self, step: int) -> None:
        if self.enabled:
            dt = time.perf_counter() - self.t0
            rate = f"{(step - self.s0) / dt:,.0f}" if dt > 0 else "-"
            self.p.update(self.task, completed=step, rate=rate)

    def __exit__(self, *exc):
        if self.enabled:
            self.p.__exit__(*exc)


def _metrics_csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else METRIC_FIELDS)  # GCAL has its own columns
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()


def start_run(cfg: dict[str, Any], out_dir: str | Path, *, progress: bool = True,
              stop_after: int | None = None, lock_wait_s: float = 0.0) -> Path:
    """Start a new run of the validated preset ``cfg`` in ``out_dir``.

    ``stop_after`` stops (as Ctrl-C would) once that many steps are done.
    ``lock_wait_s``: how long to wait for another process writing in the
    folder (:func:`cortexsim.io.folder_lock`) before refusing.
    """
    cfg = validate_preset(cfg)
    run_dir = Path(out_dir)
    if run_dir.exists() and any(p.name != LOCK_NAME for p in run_dir.iterdir()):
        raise ConfigError("--out", f"{run_dir} exists and is not empty; choose a new folder, "
                          f"or continue it with: cortexsim resume {run_dir}")
    try:
        with folder_lock(run_dir, lock_wait_s):
            return _start(cfg, run_dir, progress, stop_after)
    except OutputError as exc:
        raise exc.noted(_checkpoint_note(run_dir)) from exc


def _start(cfg: dict[str, Any], run_dir: Path, progress: bool, stop_after: int | None) -> Path:
    arch = ensure_init(cfg["experiment"]["arch"])
    atomic_write_text(run_dir / "config.toml", tomli_w.dumps(cfg))
    info = _new_info(cfg, arch)
    atomic_write_json(run_dir / "run.json", info)
    model = build_model(cfg)  # random_state is the experiment's seed
    source = build_source(cfg)
    model.initialize(source)
    return _train(run_dir, cfg, info, model, source, [], progress, stop_after)


def _new_info(cfg: dict[str, Any], arch: str) -> dict[str, Any]:
    """A fresh run.json record."""
    return {"name": cfg["experiment"]["name"], "seed": cfg["experiment"]["seed"], "arch": arch,
            "versions": versions(), "status": "running", "step": 0,
            "n_steps": cfg["train"]["n_steps"], "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "elapsed_s": 0.0}


def resume_run(run_dir: str | Path, *, progress: bool = True, stop_after: int | None = None,
               arch: str | None = None, lock_wait_s: float = 0.0) -> Path:
    """Continue an interrupted (or killed) run from its last checkpoint (from the start without one).

    ``lock_wait_s`` as for :func:`start_run`.
    """
    run_dir = Path(run_dir)
    if not (run_dir / "config.toml").is_file():
        raise ConfigError(str(run_dir), "is not a run folder (no config.toml)")
    try:
        with folder_lock(run_dir, lock_wait_s):  # read run.json and the checkpoint only once no one writes them
            return _resume(run_dir, progress, stop_after, arch)
    except OutputError as exc:
        raise exc.noted(_checkpoint_note(run_dir)) from exc


def _resume(run_dir: Path, progress: bool, stop_after: int | None, arch: str | None) -> Path:
    cfg = load_preset(run_dir / "config.toml")
    import json

    # killed between writing config.toml and run.json: nothing ran yet, start the record afresh
    info = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").is_file() else None
    if info is not None and info.get("status") == "complete":
        raise ConfigError(str(run_dir), "this run is already complete; nothing to resume")
    if arch is not None:
        cfg["experiment"]["arch"] = arch
    arch_used = ensure_init(cfg["experiment"]["arch"])
    info = info or _new_info(cfg, arch_used)
    info.update(arch=arch_used, status="running")
    for folder in (run_dir, run_dir / "snapshots"):  # half-written files of a hard kill
        remove_stale_temps(folder)
    atomic_write_json(run_dir / "run.json", info)  # says it runs again, and a refusing disk shows now
    model = build_model(cfg)
    source = build_source(cfg)
    rows: list[dict[str, Any]] = []
    ckpt = run_dir / "checkpoint.npz"
    if ckpt.is_file():
        try:
            arrays, meta = load_npz(ckpt)
        except Exception as exc:  # zip, JSON or array errors alike: the file is damaged
            raise ConfigError(str(ckpt), f"is damaged and cannot be read ({type(exc).__name__}); "
                                         "delete it to start this run over") from None
        model.set_state({**arrays, "t": meta["step"], "seed": meta["seed"], "kind": meta["kind"]}, source)
        rows = meta.get("metrics", [])
    else:  # interrupted before the first checkpoint: start over
        model.initialize(source)
    return _train(run_dir, cfg, info, model, source, rows, progress, stop_after)


def _save_checkpoint(run_dir: Path, model, rows, info) -> None:
    st = model.get_state()
    meta = {"step": st["t"], "seed": st["seed"], "kind": st["kind"], "metrics": rows,
            "arch": info["arch"], "versions": info["versions"]}
    arrays = {k: v for k, v in st.items() if isinstance(v, np.ndarray)}  # SOM: weights, periods; GCAL: its fields
    atomic_save_npz(run_dir / "checkpoint.npz", meta=meta, **arrays)


def _checkpoint_note(run_dir: Path) -> str:
    """What a refused write leaves behind, read back from disk so that the claim is checked."""
    if not (run_dir / "config.toml").is_file():
        return "nothing was written; once the folder can be written, start the run again"
    try:
        _, meta = load_npz(run_dir / "checkpoint.npz")
        kept = f"the last checkpoint (step {meta['step']}) is intact"
    except Exception:  # missing or unreadable alike: there is nothing to promise
        kept = "no checkpoint was written yet (resuming starts over)"
    return f"{kept}; once the folder can be written, continue with: cortexsim resume {run_dir}"


def _train(run_dir: Path, cfg: dict[str, Any], info: dict[str, Any], model, source, rows,
           progress: bool, stop_after: int | None) -> Path:
    out = cfg["output"]
    n_total = cfg["train"]["n_steps"]
    gcal = cfg["experiment"]["model"] == "gcal"
    if gcal:
        from . import gcal_run
    eval_x = source.sample(out["metrics_samples"], np.random.default_rng([cfg["experiment"]["seed"], 2]))
    t_start = time.perf_counter()
    elapsed0 = float(info.get("elapsed_s", 0.0))
    meta_base = {"config": cfg, "seed": cfg["experiment"]["seed"], "arch": info["arch"],
                 "versions": info["versions"]}

    def record_metrics() -> None:
        t = model.t_
        if rows and rows[-1]["step"] == t:
            return
        if gcal:
            rows.append({"step": t, **gcal_run.metrics_row(model, cfg),
                         "elapsed_s": round(elapsed0 + time.perf_counter() - t_start, 3)})
            atomic_write_text(run_dir / "metrics.csv", _metrics_csv(rows))
            return
        sig = getattr(model, "sigma_schedule_", None) or model.k_schedule_
        eps = getattr(model, "epsilon_schedule_", None) or model.alpha_schedule_
        sig, eps = sig(t), eps(t)
        rows.append({"step": t, "sigma": round(sig, 6), "epsilon": round(eps, 6),
                     "quantization_error": round(model.quantization_error(eval_x), 6),
                     "topographic_error": round(model.topographic_error(eval_x), 6),
                     "elapsed_s": round(elapsed0 + time.perf_counter() - t_start, 3)})
        atomic_write_text(run_dir / "metrics.csv", _metrics_csv(rows))

    def boundary(t: int) -> int:
        nxt = [n_total]
        for key in ("checkpoint_every", "snapshot_every", "metrics_every"):
            nxt.append((t // out[key] + 1) * out[key])
        if stop_after is not None and stop_after > t:
            nxt.append(stop_after)
        return min(nxt)

    if model.t_ == 0:
        record_metrics()
    interrupted = False
    # the flag covers the estimate's probe steps too: a Ctrl-C there also ends at the next chunk
    # boundary with a checkpoint, as one during training does
    with _sigint_flag() as stop_flag:
        if info["arch"] == "cpu" and not gcal:  # say how long before going on (run_estimate.py)
            _announce_estimate(model, source, info, boundary(model.t_) - model.t_, n_total)
        with _Progress(progress, n_total, model.t_, info["name"]) as bar:
            while model.t_ < n_total:
                target = boundary(model.t_)
                model.train_steps(source, target - model.t_, progress=lambda s, _n: bar.update(s),
                                  should_stop=stop_flag)
                t = model.t_
                if t % out["metrics_every"] == 0 or t == n_total:
                    record_metrics()
                if t % out["snapshot_every"] == 0 and t < n_total:
                    snap = gcal_run.snapshot_arrays(model, cfg) if gcal else {"weights": model.weights_}
                    atomic_save_npz(run_dir / "snapshots" / f"weights_{t:09d}.npz",
                                    meta={**meta_base, "step": t}, **snap)
                stopping = stop_flag() or (stop_after is not None and t >= stop_after)
                if t % out["checkpoint_every"] == 0 or stopping or t == n_total:
                    _save_checkpoint(run_dir, model, rows, info)
                info.update(step=t, elapsed_s=round(elapsed0 + time.perf_counter() - t_start, 3))
                if stopping and t < n_total:
                    interrupted = True
                    break
                atomic_write_json(run_dir / "run.json", info)
    if interrupted:
        info["status"] = "interrupted"
        atomic_write_json(run_dir / "run.json", info)
        raise RunInterrupted(run_dir, model.t_)
    if gcal:  # its map is measured with gratings, not read from the weights
        info["map"] = gcal_run.write_gcal_outputs(run_dir, model, cfg, meta_base)
    else:
        weights = model.weights_
        atomic_save_npz(run_dir / "weights.npz", meta={**meta_base, "step": model.t_}, weights=weights)
        _write_map_png(run_dir, weights, cfg, meta_base)
    info["status"] = "complete"
    info["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    info["final_metrics"] = rows[-1] if rows else None
    atomic_write_json(run_dir / "run.json", info)
    return run_dir


def _announce_estimate(model, source, info: dict[str, Any], max_probe: int, n_total: int) -> None:
    """Time the run's first steps on this CPU; print the estimated time and keep it in run.json."""
    import sys

    from . import run_estimate
    from .run_estimate import estimate_message, probe_rate

    probe = probe_rate(model, source, max_probe)
    if probe is None or probe["steps_per_s"] is None:
        return
    remaining = n_total - model.t_
    info["cpu_estimate"] = {"steps_per_s": round(probe["steps_per_s"], 1), "timed_steps": probe["timed_steps"],
                            "remaining_steps": remaining, "remaining_s": round(remaining / probe["steps_per_s"], 1)}
    if info["cpu_estimate"]["remaining_s"] >= run_estimate.ANNOUNCE_MIN_S:
        print(estimate_message(info["name"], remaining, probe, info["arch"]), file=sys.stderr, flush=True)


def _write_map_png(run_dir: Path, weights: np.ndarray, cfg: dict[str, Any], meta: dict[str, Any]) -> None:
    """The run's figure: orientation preference as hue, selectivity as brightness, OD borders."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis.pinwheels import find_pinwheels
    from .viz import plot_orientation_ocularity

    field = weights[..., 2] + 1j * weights[..., 3]
    phi = (np.angle(field) % (2 * np.pi)) / 2
    q = np.abs(field)
    od = weights[..., 4]
    fig, ax = plt.subplots(figsize=(6, 6))
    title = (f"{cfg['experiment']['name']}: {cfg['experiment']['model']} "
             f"{weights.shape[0]}x{weights.shape[1]}, seed {meta['seed']}, {meta['arch']}")
    periodic = cfg["sheet"]["topology"] == "torus"
    od_map = od if np.ptp(od) > 1e-6 * (1 + np.abs(od).max()) else None
    try:
        pinwheels = find_pinwheels(field, periodic=periodic)
    except CortexsimError as exc:
        # e.g. a sheet below the orientation threshold (q ~ 0): no pinwheels to
        # find, but the run is still complete and worth a picture
        pinwheels, title = None, f"{title}\n(pinwheels not drawn: {exc})"
    plot_orientation_ocularity(phi, q=q, od=od_map, ax=ax, pinwheels=pinwheels, title=title)
    from .io import atomic_savefig

    atomic_savefig(fig, run_dir / "map.png", dpi=120, bbox_inches="tight",
                   metadata={"Description": f"cortexsim {meta['versions']['cortexsim']} seed={meta['seed']} arch={meta['arch']}"})
    plt.close(fig)
