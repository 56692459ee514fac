"""Tracking a moving target with the SoftArm: error against speed, TRN with and without prediction, DLS.

Schulten & Zeller close their robot section with "tracking of moving targets" as the next
step.  Here a target point moves at a constant speed around a circle and a figure-eight
(radius 8 cm, in the workspace, seen by both cameras; :mod:`cortexsim.robot.tracking`); the
controller sees one camera frame per 0.1 s of simulated time and sends one command per
frame, the arm never settling in between.  Each frame's command is the coarse move to the
target one period ahead (predicted from its last two observations) plus the integrated
Jacobian correction of eq. [3]:

* ``trn``: the TRN + Jacobians controller of Fig. 11 (``scenes/robot_trn.toml``, trained here
  for ``--train-steps`` trials and kept in ``runs/fig_tracking/``), its coarse move and
  Jacobian averaged over the 5 nearest units (``--average``; Fig. 11's averaging, which
  smooths the command where the winner changes along the path), with the prediction;
* ``trn_no_prediction``: the same map aiming at where the target is now;
* ``dls``: the baseline with full model knowledge (ground-truth target, inverse kinematics,
  joint servo), with the same prediction.

Each (path, speed) is one lap on a fresh arm (hysteresis, creep and drift on) after the
controller's ordinary reach to the start point; the first second (the start from rest) is
left out.  ``fig_tracking.png``: mean and 90th percentile of the error (px, the mean over the
two cameras; and mm, ground truth) against speed, pooled over both paths;
``fig_tracking_view.png``: both cameras, the paths and the gripper's trail at the slowest
and fastest speed, and the per-path numbers in its record.

Usage: ``python figures/fig_tracking.py [--speeds 15 30 60 120] [--train-steps 600] [--quick] [--out DIR]``.
"""

from __future__ import annotations

import copy
import os
import sys
import time
from pathlib import Path

import numpy as np

from cortexsim.robot.controllers import load_settings, make_plant, make_targets
from cortexsim.robot.controllers.dls import DLSController
from cortexsim.robot.controllers.store import load_controller
from cortexsim.robot.controllers.training import FINAL, train
from cortexsim.robot.tracking import (PATH_KINDS, PERIOD_S, DLSTracker, TRNTracker, check_path, track,
                                      workspace_path)
from cortexsim.viz.figure_output import figure_name, figure_parser, save, work_dir

NAME = figure_name(__file__)
PRESET, BASELINE = "robot_trn", "robot_dls"
#: the three controllers of the record: (tracker kind, prediction horizon in periods)
CONTROLLERS = {"trn": ("trn", 1.0), "trn_no_prediction": ("trn", 0.0), "dls": ("dls", 1.0)}
COLORS = {"trn": "tab:blue", "trn_no_prediction": "tab:orange", "dls": "tab:gray"}
LABELS = {"trn": "TRN + prediction", "trn_no_prediction": "TRN, no prediction", "dls": "DLS baseline + prediction"}
GOAL_PX = 2.0


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def trained_trn(work: Path, steps: int, seed: int) -> Path:
    """The TRN controller file of ``steps`` training trials (trained, or resumed, here once)."""
    run = work / f"trn_s{seed}_{steps}"
    final = run / FINAL
    if final.is_file():
        return final
    settings = load_settings(PRESET)
    resume = (run / "checkpoint.npz").is_file()
    log(f"training the TRN controller ({steps} trials, seed {seed}) into {run}")
    return train(None if resume else settings, steps, seed, run, checkpoint_every=50, resume=resume)


def pooled(summaries: list[dict], runs: list) -> dict:
    """One record entry: the errors of all frames of all paths at one speed."""
    px = np.concatenate([np.asarray(r.error_px[r.warmup_frames:], float) for r in runs])
    mm = np.concatenate([np.asarray(r.error_mm[r.warmup_frames:], float) for r in runs])
    seen = px[np.isfinite(px)]
    return {"speed": summaries[0]["speed"], "mean_px": float(np.mean(seen)),
            "p90_px": float(np.percentile(seen, 90)), "mean_mm": float(np.mean(mm))}


def simulate(args) -> dict:
    work = work_dir(__file__, args.out, args.quick)
    ctl_file = Path(args.controller) if args.controller else trained_trn(work, args.train_steps, args.seed)
    trn, meta = load_controller(ctl_file)
    settings = meta["settings"]
    dls = DLSController(load_settings(BASELINE))
    gen = make_targets(settings)
    paths = {k: workspace_path(k, gen, radius=args.radius) for k in args.paths}
    checks = {k: check_path(p, gen) for k, p in paths.items()}
    outline = {k: np.array([gen.project(x) for x in p.position(np.linspace(0.0, p.length, 257))]).round(2).tolist()
               for k, p in paths.items()}
    record = {name: [] for name in CONTROLLERS}
    per_path, traces, frames = [], {}, {}
    for name, (kind, horizon) in CONTROLLERS.items():
        for speed in args.speeds:
            runs, sums = [], []
            for pk, path in paths.items():
                plant = make_plant(settings, 20_000 + args.seed)
                tracker = (TRNTracker(trn, args.gain, args.average) if kind == "trn"
                           else DLSTracker(dls, args.gain))
                try:
                    run = track(plant, tracker, path, speed, gen.project, period=args.period, laps=args.laps,
                                horizon=horizon)
                    if name == "trn" and speed in (min(args.speeds), max(args.speeds)):
                        frames.setdefault(pk, plant.last_images)
                finally:
                    plant.close()
                s = run.summary()
                runs.append(run)
                sums.append(s)
                per_path.append({"controller": name, **s})
                if speed in (min(args.speeds), max(args.speeds)):
                    traces[f"{name}/{pk}/{speed:g}"] = {
                        "target_px": np.round(run.target_px, 2).tolist(),
                        "gripper_px": np.round(run.gripper_px, 2).tolist()}
                log(f"  {name:18s} {pk:12s} {speed:6.1f} mm/s: mean {s['mean_px']:.2f} px, p90 "
                    f"{s['p90_px']:.2f} px, {s['mean_mm']:.1f} mm ({s['n_frames']} frames, {s['n_unseen']} unseen)")
            record[name].append(pooled(sums, runs))
    gen.close()
    config = {"preset": PRESET, "baseline": BASELINE, "controller_file": str(ctl_file),
              "training_steps": int(meta["steps"]), "speeds_mm_s": list(args.speeds), "paths": list(args.paths),
              "radius_m": args.radius, "period_s": args.period, "laps": args.laps, "gain": args.gain,
              "trn_average": args.average,
              "prediction_horizon_periods": 1.0, "warmup_s": 1.0, "plant_seed": 20_000 + args.seed,
              "path_checks": checks, "path_length_m": {k: p.length for k, p in paths.items()},
              "controller": copy.deepcopy(settings["controller"]), "speed_unit": "mm/s",
              "error_px": "mean over the two cameras of |gripper - target|, frames after the warm-up"}
    return {"config": config, "record": record, "per_path": per_path, "traces": traces, "frames": frames,
            "outline": outline}


def plot_errors(record: dict, config: dict):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.2))
    for name, rows in record.items():
        v = [r["speed"] for r in rows]
        axes[0].plot(v, [r["mean_px"] for r in rows], "-o", color=COLORS[name], ms=4, label=f"{LABELS[name]}, mean")
        axes[0].plot(v, [r["p90_px"] for r in rows], "--", color=COLORS[name], lw=1, label=f"{LABELS[name]}, p90")
        axes[1].plot(v, [r["mean_mm"] for r in rows], "-o", color=COLORS[name], ms=4, label=LABELS[name])
    axes[0].axhline(GOAL_PX, color="k", lw=0.8, ls=":")
    axes[0].text(min(config["speeds_mm_s"]), GOAL_PX * 1.04, f"{GOAL_PX:g} px goal", fontsize=8, va="bottom")
    for ax, unit in zip(axes, ("px", "mm")):
        ax.set_xscale("log", base=2)
        ax.set_xticks(config["speeds_mm_s"], [f"{v:g}" for v in config["speeds_mm_s"]])
        ax.set_xlabel("target speed (mm/s)")
        ax.set_ylabel(f"tracking error ({unit})")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_title("(a) camera pixels (mean over both cameras)", fontsize=10)
    axes[1].set_title("(b) ground truth, mean (mm)", fontsize=10)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Tracking a moving target: {' and '.join(config['paths'])} (r = {config['radius_m'] * 100:g} cm), "
                 f"one frame and one command per {config['period_s']:g} s, TRN after "
                 f"{config['training_steps']} trials", fontsize=10)
    fig.tight_layout()
    return fig


def plot_view(sim: dict):
    """Both cameras per path: the rendered frame, the target path, the TRN's trails, zoomed in."""
    import matplotlib.pyplot as plt

    speeds = sim["config"]["speeds_mm_s"]
    paths = [p for p in sim["config"]["paths"] if p in sim["frames"]]
    fig, axes = plt.subplots(len(paths), 2, figsize=(9, 3.9 * len(paths)), squeeze=False)
    stats = {(r["controller"], r["path"], r["speed"]): r for r in sim["per_path"]}
    for row, pk in enumerate(paths):
        for cam in range(2):
            ax = axes[row, cam]
            ax.imshow(sim["frames"][pk][cam])
            slow = sim["traces"][f"trn/{pk}/{min(speeds):g}"]
            fast = sim["traces"][f"trn/{pk}/{max(speeds):g}"]
            tgt = np.asarray(sim["outline"][pk])[:, 2 * cam:2 * cam + 2]
            ax.plot(*tgt.T, "-", color="yellow", lw=1.2, label="target path")
            for trace, speed, color in ((slow, min(speeds), "lime"), (fast, max(speeds), "magenta")):
                g = np.asarray(trace["gripper_px"])[:, 2 * cam:2 * cam + 2]
                s = stats[("trn", pk, speed)]
                ax.plot(*g.T, "-", color=color, lw=0.9,
                        label=f"gripper, {speed:g} mm/s: {s['mean_px']:.2f} px mean")
            lo, hi = tgt.min(0) - 14, tgt.max(0) + 14
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(hi[1], lo[1])
            ax.set_title(f"{pk.replace('_', '-')}, camera {cam + 1}", fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.legend(fontsize=7, loc="lower left")
    fig.suptitle("TRN + prediction tracking the target (zoomed camera views)", fontsize=10)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "a TRN of 8 trials, speeds 60 and 120 mm/s, a quarter lap")
    ap.add_argument("--speeds", type=float, nargs="+", default=[15.0, 30.0, 60.0, 120.0], help="mm/s")
    ap.add_argument("--paths", nargs="+", choices=PATH_KINDS, default=list(PATH_KINDS))
    ap.add_argument("--radius", type=float, default=0.08, help="path radius (m)")
    ap.add_argument("--period", type=float, default=PERIOD_S, help="control period = camera frame (s)")
    ap.add_argument("--laps", type=float, default=1.0)
    ap.add_argument("--gain", type=float, default=0.5, help="gain g of the integrated correction")
    ap.add_argument("--average", type=int, default=5,
                    help="TRN: average the coarse move and Jacobian over this many nearest units")
    ap.add_argument("--train-steps", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0, help="training seed (the arm's drift seed is 20000 + seed)")
    ap.add_argument("--controller", default=None, help="a trained TRN controller file instead of training")
    args = ap.parse_args(argv)
    if args.quick:
        args.speeds, args.laps, args.train_steps = [60.0, 120.0], 0.25, 8
    args.speeds = sorted(args.speeds)
    t0 = time.time()
    sim = simulate(args)
    arch = {"mujoco_gl": os.environ.get("MUJOCO_GL", "")}
    base = {"config": sim["config"], "seed": args.seed, "arch": arch}
    save(plot_errors(sim["record"], sim["config"]), NAME, {**base, **sim["record"]}, args.out)
    save(plot_view(sim), f"{NAME}_view", {**base, "part_of": NAME, "per_path": sim["per_path"],
                                          "outline_px": sim["outline"], "traces": sim["traces"]}, args.out)
    for name, rows in sim["record"].items():
        log(f"{name}: " + ", ".join(f"{r['speed']:g} mm/s {r['mean_px']:.2f}/{r['p90_px']:.2f} px "
                                    f"{r['mean_mm']:.1f} mm" for r in rows))
    log(f"wrote {args.out / NAME}.png and {NAME}_view.png in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
