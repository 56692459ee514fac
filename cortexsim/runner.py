"""Run a cortical-map preset into a run folder, with checkpoints and resume.

Run folder layout (docs/outputs.md):

    config.toml         the preset as run (validated, defaults filled, overrides applied)
    run.json            seed, arch, versions, status, step reached, timings
    metrics.csv         step, sigma, epsilon, quantization_error, topographic_error, elapsed_s
    checkpoint.npz      latest model state (weights, step, seed, metrics so far)
    snapshots/weights_<step>.npz   periodic weights (H, W, D)
    weights.npz         final weights (H, W, D) with provenance in its `meta`
    map.png             orientation preference (colour), selectivity (brightness), OD borders

Every file is written atomically; an interrupted run loses at most the steps
since its last checkpoint, and Ctrl-C writes one before exiting.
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
from .io import atomic_save_npz, atomic_write_json, atomic_write_text, load_npz, versions
from .presets import load_preset, validate_preset

METRIC_FIELDS = ("step", "sigma", "epsilon", "quantization_error", "topographic_error", "elapsed_s")


class RunInterrupted(CortexsimError):
    """Training stopped early (Ctrl-C); a checkpoint was written."""

    def __init__(self, run_dir: Path, step: int):
        self.run_dir, self.step = run_dir, step
        super().__init__(f"interrupted at step {step}; checkpoint written. Continue with: cortexsim resume {run_dir}")


def build_source(cfg: dict[str, Any]):
    """The stimulus source a preset's [features] table describes."""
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
    w = csv.DictWriter(buf, fieldnames=METRIC_FIELDS)
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()


def start_run(cfg: dict[str, Any], out_dir: str | Path, *, progress: bool = True,
              stop_after: int | None = None) -> Path:
    """Start a new run of the validated preset ``cfg`` in ``out_dir``.

    ``stop_after`` stops (as Ctrl-C would) once that many steps are done.
    """
    cfg = validate_preset(cfg)
    run_dir = Path(out_dir)
    if run_dir.exists() and any(run_dir.iterdir()):
        raise ConfigError("--out", f"{run_dir} exists and is not empty; choose a new folder, "
                          f"or continue it with: cortexsim resume {run_dir}")
    run_dir.mkdir(parents=True, exist_ok=True)
    arch = ensure_init(cfg["experiment"]["arch"])
    atomic_write_text(run_dir / "config.toml", tomli_w.dumps(cfg))
    info = {"name": cfg["experiment"]["name"], "seed": cfg["experiment"]["seed"], "arch": arch,
            "versions": versions(), "status": "running", "step": 0,
            "n_steps": cfg["train"]["n_steps"], "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "elapsed_s": 0.0}
    atomic_write_json(run_dir / "run.json", info)
    model = build_model(cfg)
    source = build_source(cfg)
    model.seed_ = cfg["experiment"]["seed"]
    model.t_ = 0
    model._setup(source)
    model._w.from_numpy(model._initial_weights(source))
    return _train(run_dir, cfg, info, model, source, [], progress, stop_after)


def resume_run(run_dir: str | Path, *, progress: bool = True, stop_after: int | None = None,
               arch: str | None = None) -> Path:
    """Continue an interrupted run from its last checkpoint."""
    run_dir = Path(run_dir)
    if not (run_dir / "config.toml").is_file():
        raise ConfigError(str(run_dir), "is not a run folder (no config.toml)")
    cfg = load_preset(run_dir / "config.toml")
    import json

    info = json.loads((run_dir / "run.json").read_text())
    if info.get("status") == "complete":
        raise ConfigError(str(run_dir), "this run is already complete; nothing to resume")
    if arch is not None:
        cfg["experiment"]["arch"] = arch
    info["arch"] = ensure_init(cfg["experiment"]["arch"])
    model = build_model(cfg)
    source = build_source(cfg)
    rows: list[dict[str, Any]] = []
    ckpt = run_dir / "checkpoint.npz"
    if ckpt.is_file():
        arrays, meta = load_npz(ckpt)
        model.set_state({**arrays, "t": meta["step"], "seed": meta["seed"], "kind": meta["kind"]}, source)
        rows = meta.get("metrics", [])
    else:  # interrupted before the first checkpoint: start over
        model.seed_ = cfg["experiment"]["seed"]
        model.t_ = 0
        model._setup(source)
        model._w.from_numpy(model._initial_weights(source))
    return _train(run_dir, cfg, info, model, source, rows, progress, stop_after)


def _save_checkpoint(run_dir: Path, model, rows, info) -> None:
    st = model.get_state()
    meta = {"step": st["t"], "seed": st["seed"], "kind": st["kind"], "metrics": rows,
            "arch": info["arch"], "versions": info["versions"]}
    atomic_save_npz(run_dir / "checkpoint.npz", meta=meta, weights=st["weights"], periods=st["periods"])


def _train(run_dir: Path, cfg: dict[str, Any], info: dict[str, Any], model, source, rows,
           progress: bool, stop_after: int | None) -> Path:
    out = cfg["output"]
    n_total = cfg["train"]["n_steps"]
    eval_x = source.sample(out["metrics_samples"], np.random.default_rng([cfg["experiment"]["seed"], 2]))
    t_start = time.perf_counter()
    elapsed0 = float(info.get("elapsed_s", 0.0))
    meta_base = {"config": cfg, "seed": cfg["experiment"]["seed"], "arch": info["arch"],
                 "versions": info["versions"]}

    def record_metrics() -> None:
        t = model.t_
        if rows and rows[-1]["step"] == t:
            return
        sig = model.sigma_schedule(t) if hasattr(model, "sigma_schedule") else model.k_schedule(t)
        eps = model.epsilon_schedule(t) if hasattr(model, "epsilon_schedule") else model.alpha_schedule(t)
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
    with _sigint_flag() as stop_flag, _Progress(progress, n_total, model.t_, info["name"]) as bar:
        while model.t_ < n_total:
            target = boundary(model.t_)
            model.train_steps(source, target - model.t_, progress=lambda s, _n: bar.update(s),
                              should_stop=stop_flag)
            t = model.t_
            if t % out["metrics_every"] == 0 or t == n_total:
                record_metrics()
            if t % out["snapshot_every"] == 0 and t < n_total:
                atomic_save_npz(run_dir / "snapshots" / f"weights_{t:09d}.npz",
                                meta={**meta_base, "step": t}, weights=model.weights)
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
    weights = model.weights
    atomic_save_npz(run_dir / "weights.npz", meta={**meta_base, "step": model.t_}, weights=weights)
    _write_map_png(run_dir, weights, cfg, meta_base)
    info["status"] = "complete"
    info["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    info["final_metrics"] = rows[-1] if rows else None
    atomic_write_json(run_dir / "run.json", info)
    return run_dir


def _write_map_png(run_dir: Path, weights: np.ndarray, cfg: dict[str, Any], meta: dict[str, Any]) -> None:
    """The run's figure: orientation preference as hue, selectivity as brightness, OD borders."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
        plot_orientation_ocularity(phi, q=q, od=od_map, ax=ax, periodic=periodic, title=title)
    except CortexsimError as exc:
        # e.g. a sheet below the orientation threshold (q ~ 0): no pinwheels to
        # find, but the run is still complete and worth a picture
        ax.clear()
        plot_orientation_ocularity(phi, q=q, od=od_map, ax=ax, periodic=periodic, pinwheels=False,
                                   title=f"{title}\n(pinwheels not drawn: {exc})")
    from .io import atomic_savefig

    atomic_savefig(fig, run_dir / "map.png", dpi=120, bbox_inches="tight",
                   metadata={"Description": f"cortexsim {meta['versions']['cortexsim']} seed={meta['seed']} arch={meta['arch']}"})
    plt.close(fig)
