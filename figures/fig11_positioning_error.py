"""Fig. 11: positioning error of the TRN + Jacobian controller against learning steps.

Fig. 11 of Schulten & Zeller (after Hesselroth et al. 1994): the final error between
gripper and target (camera pixels; 1 px ~ 3 mm) after a few hundred learning steps of
a 200-unit neural gas with per-unit Jacobians (eqs. [2]-[3]) on the real SoftArm.
Here, on the simulated 3-DoF SoftArm with hysteresis, creep and drift on:

(a) error in pixels after the coarse move and the eq. [3] corrections, against
    learning steps, for no cooperation (units learn alone), cooperation (rank
    neighbourhood shrinking over training), and cooperation + averaging of the
    motor response over the 5 nearest units after training;
(b) the same in millimetres (ground truth);
(c) the movements a reach took after its coarse move (corrections, probes, restarts, returns);
(d) long drift, from the long-drift experiment (``figures/fig11_long_drift.py``,
    read through :func:`cortexsim.robot.experiments.drift_store.open_store`): the
    preset's gain wander plus a slow muscle ageing over 480 movements (~80 simulated
    minutes), targets the drifted arm can reach, the full controller, 5 seeds: the
    600-step maps frozen versus learning theta and a shared offset during use.
    The panel is left out while the long-drift runs are missing from ``--out``.

``fig11_positioning_error_strong_drift.png``: a single-seed run under a drift 2x
stronger and 6x faster than the preset's, 3 corrections per movement (the map frozen,
continued learning with Widrow-Hoff rates floored at 0.3, and the same plus a shared
slow output offset), simulated here (``--drift-moves``, ``--drift-only``).

The controller is the preset's (``robot_trn``): up to 10 corrections with the adaptive
gain (``backtrack``), and for a reach that ended above 1 px up to two series on a Jacobian
measured by probing each DoF and two restarts (``correction_probes``, ``correction_restarts``);
the dotted line in (a) is the 1 px goal.  Black markers at the last step: the cooperative maps
on ``--wide-targets`` (100) other targets, mean and 90th percentile.  The strong-drift run keeps
eq. [3]'s 3 corrections alone (no probes): its point is the map's own accuracy.

Usage: ``python figures/fig11_positioning_error.py [--seeds 2] [--steps 600] [--quick] [--out DIR]``.
The simulated curves are kept in the figure's JSON, ``<out>/fig11_positioning_error.json``
(``--replot`` draws from it without simulating).
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

from cortexsim.io import versions
from cortexsim.robot.controllers import build_controller, load_settings, make_plant, make_targets
from cortexsim.robot.controllers.evaluation import evaluate_controller
from cortexsim.robot.controllers.settings import EQ3_CORRECTIONS_ONLY
from cortexsim.robot.controllers.training import trial_rngs
from cortexsim.robot.experiments.drift_store import open_store
from cortexsim.viz.figure_output import figure_name, figure_parser, load, save

NAME = figure_name(__file__)
PRESET = "robot_trn"
AVERAGE = 5
# The strong-drift run: the preset's drift (std 0.03, 1800 s) made 2x stronger and 6x faster,
# so that a few hundred movements span several correlation times.
DRIFT_STD, DRIFT_TIME = 0.06, 300.0


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def learning_curve(settings: dict, seed: int, checkpoints: list[int], n_targets: int,
                   averaging: bool, n_wide: int = 0) -> dict:
    """Train on one arm; at each checkpoint evaluate on held-out targets (on a second arm).

    ``n_wide``: after the last checkpoint, also on that many other targets (seed 30,000 + seed),
    on a third arm, so that the tail of the error is measured on more than ``n_targets``.
    """
    plant = make_plant(settings, seed)
    gen = make_targets(settings)
    test = gen.sample(n_targets, seed=10_000 + seed)
    eval_plant = make_plant(settings, 20_000 + seed)
    ctl = build_controller(settings, seed, plant, gen)
    curve = {"steps": [], "px": [], "mm": [], "px_avg": [], "mm_avg": [], "corrections": []}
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
        curve["corrections"].append(r["mean_corrections"])
        msg = f"  seed {seed} {settings['controller']['cooperation']:>4} step {done:4d}: {r['mean_px']:.2f} px"
        if averaging:
            ra = evaluate_controller(ctl, eval_plant, test, n_average=AVERAGE)
            curve["final_avg"] = {k: v for k, v in ra.items()}
            curve["px_avg"].append(ra["mean_px"])
            curve["mm_avg"].append(ra["mean_mm"])
            msg += f", averaged {ra['mean_px']:.2f} px"
        log(msg + f" ({r['mean_corrections']:.1f} corrections)")
    if n_wide:
        wide_plant = make_plant(settings, 40_000 + seed)
        curve["wide"] = evaluate_controller(ctl, wide_plant, gen.sample(n_wide, seed=30_000 + seed))
        wide_plant.close()
        w = curve["wide"]
        log(f"  seed {seed} step {done}, {n_wide} more targets: {w['mean_px']:.2f} px mean, "
            f"{w['p90_px']:.2f} p90, {w['mean_mm']:.1f} mm, {w['n_unseen']} unseen")
    for p in (plant, eval_plant, gen):
        p.close()
    curve["final_state"] = ctl
    return curve


# Each mode sets the keys that define it: the preset's own shared_correction (0.2 since the
# long-drift work) would otherwise make "learning" the same run as "learning + shared offset".
# continued_jacobians is the preset's (false: theta and the offset learn, the Jacobians stay).
DRIFT_MODES = {
    "frozen": {},
    "learning": {"continued_rate_floor": 0.3, "shared_correction": 0.0},
    "learning + shared offset": {"continued_rate_floor": 0.3, "shared_correction": 0.2},
}
DRIFT_CORRECTIONS = 3   # few corrections, so that the map's own accuracy shows


def drift_experiment(settings: dict, controller_state: dict, seed: int, n_moves: int) -> dict:
    """Frozen versus continued learning under strong, fast drift, on identical arms and targets."""
    from cortexsim.robot.controllers.trn import TRNController

    drifty = copy.deepcopy(settings)
    drifty["arm_preset"]["drift"].update(stationary_std=DRIFT_STD, time_constant=DRIFT_TIME)
    gen = make_targets(settings)
    out = {}
    for mode, extra in DRIFT_MODES.items():
        s = copy.deepcopy(settings)
        s["controller"].update(EQ3_CORRECTIONS_ONLY)    # 3 corrections: the map's own accuracy, no probes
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
               "n_targets": args.targets, "n_wide_targets": args.wide_targets, "average": AVERAGE, "runs": {"none": [], "rank": []},
               "controller": copy.deepcopy(base["controller"])}
    last_state = None
    for seed in range(args.seeds):
        for coop in ("none", "rank"):
            s = copy.deepcopy(base)
            s["controller"]["cooperation"] = coop
            curve = learning_curve(s, seed, checkpoints, args.targets, averaging=(coop == "rank"),
                                   n_wide=args.wide_targets if coop == "rank" else 0)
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


def strong_drift_panel(ax, drift: dict, window: int = 20) -> None:
    """The single-seed strong-drift run: running means of the error against simulated time."""
    window = min(window, *(len(d["final_px"]) for d in drift.values()))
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
    ax.set_title(f"strong drift (std {DRIFT_STD}, {DRIFT_TIME:.0f} s), one seed: frozen vs continued learning")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


#: panel (d): the long-drift modes drawn, with their colours and legend names
LONG_DRIFT_MODES = {"frozen": ("tab:gray", "frozen map"),
                    "learning theta only + shared offset": ("tab:green", "learning θ + shared offset")}


def long_drift_data(out: Path) -> dict | None:
    """Panel (d)'s data from the long-drift store in ``out``: the longest run of the ``slow``
    condition with the full controller and reachable targets, and the no-drift reference
    (``none``, full controller, frozen) of the same maps; None when the store has none."""
    from cortexsim.robot.experiments import drift

    store = open_store(out)
    found = list(store.select(condition="slow", corrections="preset", targets="reachable"))
    if not found:
        return None
    key, runs = max(found, key=lambda kr: kr[0].moves)
    modes = {m: runs[m] for m in LONG_DRIFT_MODES if m in runs}
    if not modes:
        return None
    summaries = {m: {s: drift.summary(r) for s, r in seeds.items()} for m, seeds in modes.items()}
    ref = [r for k, r in store.select(condition="none", corrections="preset") if "frozen" in r]
    ref_h = None
    if ref:
        frozen = max(ref, key=lambda r: len(next(iter(r["frozen"].values()))["final_px"]))["frozen"]
        ref_h = float(np.mean([drift.summary(r)["final_second_half"] for r in frozen.values()]))
    block = min(drift.BLOCK, max(1, key.moves // 4))       # 20 movements; fewer for a --quick run
    return {"key": vars(key), "runs": modes, "block": block, "no_drift_final_second_half": ref_h,
            "final_second_half": {m: {str(s): v["final_second_half"] for s, v in ss.items()}
                                  for m, ss in summaries.items()},
            "coarse_second_half": {m: {str(s): v["coarse_second_half"] for s, v in ss.items()}
                                   for m, ss in summaries.items()}}


def long_drift_panel(ax, data: dict) -> None:
    """Block means over the seeds (band: min..max) of the error after the coarse move (dotted)
    and at the end of the movement (solid), against simulated time."""
    from cortexsim.robot.experiments.drift import describe

    block = data["block"]

    def blocks(v):
        a = np.array(v, float)[: len(v) // block * block].reshape(-1, block)
        with np.errstate(all="ignore"):
            return np.array([np.nanmean(b) if np.isfinite(b).any() else np.nan for b in a])

    for mode, seeds in data["runs"].items():
        color, label = LONG_DRIFT_MODES[mode]
        t = np.mean([blocks(r["time_s"]) for r in seeds.values()], axis=0) / 60.0
        for key, style in (("coarse_px", ":"), ("final_px", "-")):
            y = np.array([blocks(r[key]) for r in seeds.values()])
            mean = np.nanmean(y, axis=0)
            if key == "final_px":
                h = np.mean(list(data["final_second_half"][mode].values()))
                name = f"{label}, end of movement (2nd half {h:.2f} px)"
            else:
                h = np.mean(list(data["coarse_second_half"][mode].values()))
                name = f"{label}, coarse move (2nd half {h:.1f} px)"
            ax.plot(t, mean, style, color=color, marker="o" if key == "final_px" else None, ms=3, label=name)
            if len(seeds) > 1 and key == "final_px":
                ax.fill_between(t, np.nanmin(y, axis=0), np.nanmax(y, axis=0), color=color, alpha=0.15, lw=0)
    if data["no_drift_final_second_half"] is not None:
        ax.axhline(data["no_drift_final_second_half"], color="k", ls="--", lw=1,
                   label=f"frozen, no drift ({data['no_drift_final_second_half']:.2f} px)")
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_yscale("log")
    k = data["key"]
    n = len(next(iter(data["runs"].values())))
    ax.set_ylim(0.2, 500)     # room for the legend above the coarse-move curves
    ax.set_xlabel("simulated time under drift (min)")
    ax.set_ylabel(f"error (px), block means of {block} movements")
    ax.set_title(f"(d) long drift: {describe(k['condition'])}\n{k['moves']} movements, reachable targets,\n"
                 f"full controller, no probes, {n} seed{'s' if n > 1 else ''}", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


def plot(results: dict, long_drift: dict | None):
    import matplotlib.pyplot as plt

    panels = 4 if long_drift else 3
    fig, axes = plt.subplots(1, panels, figsize=(5 * panels, 4.2))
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
    wide = [r["wide"] for r in results["runs"]["rank"] if "wide" in r]
    if wide:
        for ax, unit in zip(axes[:2], ("px", "mm")):
            ax.plot([x[-1]] * len(wide), [w[f"mean_{unit}"] for w in wide], "D", color="k", ms=5, mfc="none",
                    label=f"cooperation, {wide[0]['n_targets']} more targets (mean per seed)")
            ax.plot([x[-1]] * len(wide), [w[f"p90_{unit}"] for w in wide], "^", color="k", ms=5, mfc="none",
                    label="the same, 90th percentile")
    axes[0].axhline(1.0, color="k", lw=0.8, ls=":")
    axes[0].legend(fontsize=8)
    axes[0].set_title("(a) gripper-target error, camera pixels")
    axes[1].set_title("(b) ground truth, millimetres")
    if all("corrections" in r for r in results["runs"]["none"] + results["runs"]["rank"]):
        _band(axes[2], x, results["runs"]["none"], "corrections", "no cooperation", "tab:red")
        _band(axes[2], x, results["runs"]["rank"], "corrections", "cooperation", "tab:blue")
        axes[2].set_xlabel("learning steps")
        axes[2].set_ylabel("movements after the coarse one, per reach")
        axes[2].set_title("(c) effort: corrections, probes, restarts, returns")
        axes[2].grid(True, alpha=0.3)
        axes[2].legend(fontsize=8)
        axes[2].set_ylim(bottom=0)
    if long_drift:
        long_drift_panel(axes[3], long_drift)
    axes[0].text(x[-1], 1.05, "1 px", ha="right", va="bottom", fontsize=8)
    n = len(results["seeds"])
    fig.suptitle(f"Fig. 11 -- TRN + Jacobians on the simulated SoftArm (hysteresis, creep, drift on; "
                 f"{n} seed{'s' if n > 1 else ''}, {results['n_targets']} held-out targets)", fontsize=10)
    fig.tight_layout()
    return fig


def plot_strong_drift(results: dict):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    strong_drift_panel(ax, results["drift"])
    fig.tight_layout()
    return fig


def headline(results: dict) -> dict:
    """The mean errors after training, per seed, as the README and fig_kohonen_control quote them."""
    out = {"steps": results["steps"]}
    for name, coop, suffix in (("no cooperation", "none", ""), ("cooperation", "rank", ""),
                               ("cooperation + averaging", "rank", "_avg")):
        runs = results["runs"][coop]
        for unit in ("px", "mm"):
            vals = [r[f"{unit}{suffix}"][-1] for r in runs]
            out.setdefault(name, {})[unit] = vals
            out[name][f"{unit}_mean"] = float(np.nanmean(vals))
    wide = [r["wide"] for r in results["runs"]["rank"] if "wide" in r]
    if wide:
        out["cooperation, more targets"] = {
            "n_targets": wide[0]["n_targets"],
            **{key: [w[key] for w in wide] for key in ("mean_px", "p90_px", "mean_mm", "p90_mm", "n_unseen",
                                                        "mean_corrections")}}
    return out


#: keys of the figure's record that are provenance, not simulated results
RECORD_KEYS = ("figure", "image", "config", "seed", "backend", "versions", "headline", "long_drift",
               "part_of")


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "1 seed, 20 steps, 4 targets, 10 strong-drift moves")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--targets", type=int, default=20, help="held-out targets per evaluation")
    ap.add_argument("--drift-moves", type=int, default=300, help="movements of the strong-drift run")
    ap.add_argument("--wide-targets", type=int, default=100,
                    help="after training, the cooperative maps also on this many other targets (0: not)")
    ap.add_argument("--replot", action="store_true", help="draw from the figure's JSON")
    ap.add_argument("--drift-only", action="store_true",
                    help="retrain one cooperative map and redo the strong-drift run into the figure's JSON")
    args = ap.parse_args(argv)
    if args.quick:
        args.seeds, args.steps, args.targets, args.drift_moves, args.wide_targets = 1, 20, 4, 10, 6
    if args.replot or args.drift_only:
        rec = load(NAME, args.out)
        if rec is None:
            raise SystemExit(f"{args.out / NAME}.json: nothing to replot; simulate first")
        results = {k: v for k, v in rec.items() if k not in RECORD_KEYS}
        results["versions"] = results.pop("simulated_with", rec.get("versions"))
    if args.drift_only:
        s = load_settings(PRESET)
        s["controller"]["n_steps"] = results["steps"]
        curve = learning_curve(s, 0, [results["steps"]], 5, averaging=False)
        results["drift"] = drift_experiment(s, curve["final_state"].get_state(), 0, args.drift_moves)
        results["drift_params"] = {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME}
        results["versions"] = versions()
    elif not args.replot:
        results = simulate(args)
    long_drift = long_drift_data(args.out)
    meta = {"config": {"preset": PRESET, "steps": results["steps"], "n_targets": results["n_targets"],
                       "controller": "the record's 'controller'"}, "seed": results["seeds"],
            "headline": headline(results),
            "long_drift": None if long_drift is None else {k: v for k, v in long_drift.items() if k != "runs"}}
    sim = {k: v for k, v in results.items() if k != "versions"}
    save(plot(results, long_drift), NAME, {**meta, **sim, "simulated_with": results["versions"]}, args.out)
    log(f"wrote {args.out / NAME}.png")
    if isinstance(results.get("drift"), dict) and "frozen" in results["drift"]:
        save(plot_strong_drift(results), f"{NAME}_strong_drift",
             {"part_of": NAME, "config": meta["config"], "seed": 0,
              "drift_params": {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME,
                               "corrections": DRIFT_CORRECTIONS}}, args.out)
        log(f"wrote {args.out / NAME}_strong_drift.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
