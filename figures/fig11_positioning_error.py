"""Fig. 11: positioning error of the TRN + Jacobian controller against learning steps.

Seed Fig. 11 (Hesselroth et al. 1994): the final error between gripper and
target (camera pixels; 1 px ~ 3 mm) after a few hundred learning steps of a
200-unit neural gas with per-unit Jacobians on the real SoftArm.  Here, on the
simulated 3-DoF SoftArm with hysteresis, creep and drift on:

(a) error in pixels after the coarse move and the eq. [3] corrections, against
    learning steps, for no cooperation (units learn alone), cooperation (rank
    neighbourhood shrinking over training), and cooperation + averaging of the
    motor response over the 5 nearest units after training;
(b) the same in millimetres (ground truth);
(c) long-time drift (a drift 2x stronger and 6x faster than the preset's), with
    3 corrections per movement: the trained map frozen, continued learning
    (Widrow-Hoff rates floored at 0.3, cooperation range 3 ranks), and continued
    learning plus a shared slow output offset (``shared_correction``); also
    written alone to ``figures/output/fig11_drift.png``.  One seed, one drift
    realisation: the several-seed comparison, with a monotone ageing of the
    muscles besides, is ``figures/fig11_long_drift.py``.

The controller is the preset's (``scenes/robot_trn.toml``): up to 10 corrections with
the adaptive gain (``backtrack``); the dotted line in (a) is the 1 px goal.

Usage: ``python figures/fig11_positioning_error.py [--seeds 2] [--steps 600] [--quick]``.
Results are cached in ``figures/output/fig11_positioning_error.json``
(``--replot`` draws from it without simulating).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path

import numpy as np

from cortexsim.io import atomic_savefig

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cortexsim.io import atomic_write_json, versions  # noqa: E402
from robot.controllers import build_controller, load_settings, make_plant, make_targets  # noqa: E402
from robot.controllers.evaluation import evaluate_controller  # noqa: E402
from robot.controllers.training import trial_rngs  # noqa: E402

OUT = ROOT / "figures" / "output"
PRESET = ROOT / "scenes" / "robot_trn.toml"
AVERAGE = 5
# Panel (c): the preset's drift (std 0.03, 1800 s) made 2x stronger and 6x faster, so that
# a few hundred movements span several correlation times.
DRIFT_STD, DRIFT_TIME = 0.06, 300.0


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def learning_curve(settings: dict, seed: int, checkpoints: list[int], n_targets: int,
                   averaging: bool) -> dict:
    """Train on one arm; at each checkpoint evaluate on held-out targets (on a second arm)."""
    plant = make_plant(settings, seed)
    gen = make_targets(settings)
    test = gen.sample(n_targets, seed=10_000 + seed)
    eval_plant = make_plant(settings, 20_000 + seed)
    ctl = build_controller(settings, seed, plant, gen)
    curve = {"steps": [], "px": [], "mm": [], "px_avg": [], "mm_avg": []}
    done = 0
    for target_step in checkpoints:
        while done < target_step:
            target_rng, explore_rng = trial_rngs(seed, done)
            ctl.train_trial(plant, gen.draw(target_rng)[0], explore_rng)
            done += 1
        r = evaluate_controller(ctl, eval_plant, test)
        curve["final"] = {k: v for k, v in r.items()}
        curve["steps"].append(done)
        curve["px"].append(r["mean_px"])
        curve["mm"].append(r["mean_mm"])
        msg = f"  seed {seed} {settings['controller']['cooperation']:>4} step {done:4d}: {r['mean_px']:.2f} px"
        if averaging:
            ra = evaluate_controller(ctl, eval_plant, test, n_average=AVERAGE)
            curve["final_avg"] = {k: v for k, v in ra.items()}
            curve["px_avg"].append(ra["mean_px"])
            curve["mm_avg"].append(ra["mean_mm"])
            msg += f", averaged {ra['mean_px']:.2f} px"
        log(msg + f" ({r['mean_corrections']:.1f} corrections)")
    for p in (plant, eval_plant, gen):
        p.close()
    curve["final_state"] = ctl
    return curve


DRIFT_MODES = {
    "frozen": {},
    "learning": {"continued_rate_floor": 0.3},
    "learning + shared offset": {"continued_rate_floor": 0.3, "shared_correction": 0.2},
}
DRIFT_CORRECTIONS = 3   # few corrections, so that the map's own accuracy shows


def drift_experiment(settings: dict, controller_state: dict, seed: int, n_moves: int) -> dict:
    """Frozen versus continued learning under strong, fast drift, on identical arms and targets."""
    from robot.controllers.trn import TRNController

    drifty = copy.deepcopy(settings)
    drifty["arm_preset"]["drift"].update(stationary_std=DRIFT_STD, time_constant=DRIFT_TIME)
    gen = make_targets(settings)
    out = {}
    for mode, extra in DRIFT_MODES.items():
        s = copy.deepcopy(settings)
        s["controller"].update(extra)
        plant = make_plant(drifty, 30_000 + seed)
        ctl = TRNController(s, plant.n_outputs, np.zeros((2, 4)), np.zeros((3, 2)), seed)
        ctl.set_state(controller_state)
        coarse, final, times = [], [], []
        rng = np.random.default_rng([seed, 40])
        for i in range(n_moves):
            px, _ = gen.draw(rng)
            reach = ctl.reach(plant, px, n_corrections=DRIFT_CORRECTIONS, learn=(mode != "frozen"))
            coarse.append(reach.errors_px[0])
            final.append(reach.final_error_px)
            times.append(plant.arm.time)
        out[mode] = {"coarse_px": coarse, "final_px": final, "time_s": times}
        log(f"  drift {mode}: coarse {np.nanmean(coarse[-n_moves // 2:]):.2f} px, "
            f"final {np.nanmean(final[-n_moves // 2:]):.2f} px over the second half")
        plant.close()
    gen.close()
    return out


def simulate(args: argparse.Namespace) -> dict:
    base = load_settings(PRESET)
    base["controller"]["n_steps"] = args.steps
    checkpoints = sorted({0, *[s for s in (100, 300) if s < args.steps], args.steps})
    results = {"checkpoints": checkpoints, "seeds": list(range(args.seeds)), "steps": args.steps,
               "n_targets": args.targets, "average": AVERAGE, "runs": {"none": [], "rank": []},
               "controller": copy.deepcopy(base["controller"])}
    last_state = None
    for seed in range(args.seeds):
        for coop in ("none", "rank"):
            s = copy.deepcopy(base)
            s["controller"]["cooperation"] = coop
            curve = learning_curve(s, seed, checkpoints, args.targets, averaging=(coop == "rank"))
            ctl = curve.pop("final_state")
            if coop == "rank" and seed == 0:
                last_state, last_settings = ctl.get_state(), s
            results["runs"][coop].append(curve)
    if args.drift_moves > 0 and last_state is not None:
        results["drift"] = drift_experiment(last_settings, last_state, 0, args.drift_moves)
    results["versions"] = versions()
    return results


def _band(ax, x, runs, key, label, color, style="-"):
    y = np.array([r[key] for r in runs], float)
    m = np.nanmean(y, axis=0)
    ax.plot(x, m, style, color=color, marker="o", ms=3, label=label)
    if len(runs) > 1:
        ax.fill_between(x, np.nanmin(y, axis=0), np.nanmax(y, axis=0), color=color, alpha=0.15, lw=0)


DRIFT_COLORS = {"frozen": "tab:gray", "learning": "tab:blue", "learning + shared offset": "tab:purple"}


def drift_panel(ax, drift: dict, window: int = 20) -> None:
    for mode, d in drift.items():
        color = DRIFT_COLORS.get(mode, "k")
        t = np.array(d["time_s"]) / 60.0
        for key, style in (("coarse_px", ":"), ("final_px", "-")):
            y = np.array(d[key], float)
            smooth = np.convolve(np.nan_to_num(y, nan=np.nanmean(y)), np.ones(window) / window, mode="valid")
            ax.plot(t[window - 1:], smooth, style, color=color,
                    label=f"{mode}, {'coarse move' if key == 'coarse_px' else f'after {DRIFT_CORRECTIONS} corrections'}")
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("simulated time under strong drift (min)")
    ax.set_ylabel(f"error (px), running mean of {window} movements")
    ax.set_title(f"(c) drift (std {DRIFT_STD}, {DRIFT_TIME:.0f} s): frozen vs continued learning")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


def plot_drift(results: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    drift_panel(ax, results["drift"])
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)


def plot(results: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    has_drift = "drift" in results
    fig, axes = plt.subplots(1, 3 if has_drift else 2, figsize=(15 if has_drift else 10, 4.2))
    x = results["checkpoints"]
    for ax, unit in zip(axes[:2], ("px", "mm")):
        _band(ax, x, results["runs"]["none"], unit, "no cooperation", "tab:red")
        _band(ax, x, results["runs"]["rank"], unit, "cooperation", "tab:blue")
        _band(ax, x, results["runs"]["rank"], f"{unit}_avg", f"cooperation + averaging ({results['average']} units)",
              "tab:green", "--")
        ax.set_yscale("log")
        ax.set_xlabel("learning steps")
        ax.set_ylabel(f"mean positioning error ({unit})")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].axhline(1.0, color="k", lw=0.8, ls=":")
    axes[0].legend(fontsize=8)
    axes[0].set_title("(a) gripper-target error, camera pixels")
    axes[1].set_title("(b) ground truth, millimetres")
    if has_drift:
        drift_panel(axes[2], results["drift"])
    axes[0].text(x[-1], 1.05, "1 px", ha="right", va="bottom", fontsize=8)
    n = len(results["seeds"])
    fig.suptitle(f"Fig. 11 -- TRN + Jacobians on the simulated SoftArm (hysteresis, creep, drift on; "
                 f"{n} seed{'s' if n > 1 else ''}, {results['n_targets']} held-out targets)", fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--targets", type=int, default=20, help="held-out targets per evaluation")
    ap.add_argument("--drift-moves", type=int, default=300)
    ap.add_argument("--quick", action="store_true", help="1 seed, 60 steps, 8 targets, 30 drift moves")
    ap.add_argument("--replot", action="store_true", help="draw from the cached JSON")
    ap.add_argument("--drift-only", action="store_true",
                    help="retrain one cooperative map and redo panel (c) into the cached JSON")
    args = ap.parse_args()
    if args.quick:
        args.seeds, args.steps, args.targets, args.drift_moves = 1, 60, 8, 30
    cache = OUT / "fig11_positioning_error.json"
    if args.replot:
        results = json.loads(cache.read_text())
    elif args.drift_only:
        results = json.loads(cache.read_text())
        s = load_settings(PRESET)
        s["controller"]["n_steps"] = results["steps"]
        curve = learning_curve(s, 0, [results["steps"]], 5, averaging=False)
        results["drift"] = drift_experiment(s, curve["final_state"].get_state(), 0, args.drift_moves)
        results["drift_params"] = {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME}
        atomic_write_json(cache, results)
    else:
        results = simulate(args)
        atomic_write_json(cache, results)
    plot(results, OUT / "fig11_positioning_error.png")
    if "drift" in results and isinstance(results["drift"], dict) and "frozen" in results["drift"]:
        plot_drift(results, OUT / "fig11_drift.png")
    log(f"wrote {OUT / 'fig11_positioning_error.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
