"""The Kohonen sensory-motor control of the SoftArm (Schulten & Zeller eqs. [4]-[10]) beside the TRN and the baseline.

(a) Mean positioning error (mm, and % of the workspace) of the Kohonen
    controller against exploration steps (Schulten & Zeller: ~3,000 steps, ~12 %
    of the workspace on the real SoftArm), with the TRN controller (Fig. 11's
    result, read from its record in ``--out`` when it is there) and the
    model-based DLS baseline as references.
(b) Why: the *discretisation floor* -- the image distance from each target to
    the nearest neuron's visual prototype r_j (no lookup can do better than the
    neuron nearest the target) -- against the error actually reached; and the
    cost of *two sensory spaces in one map*: how far (px) the winner's visual
    prototype is from the target when chosen with the current joint angles
    Theta (first iteration) versus with the target's own final Theta.

Usage: ``python figures/fig_kohonen_control.py [--steps 3000] [--targets 20] [--quick] [--out DIR]``;
``--replot`` draws from the figure's JSON without simulating.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from cortexsim.io import versions
from cortexsim.robot.controllers import build_controller, load_settings, make_plant, make_targets
from cortexsim.robot.controllers.evaluation import evaluate_controller
from cortexsim.robot.controllers.plant import pixel_error
from cortexsim.robot.controllers.training import trial_rngs
from cortexsim.viz.figure_output import figure_name, figure_parser, load, save

NAME = figure_name(__file__)
PRESET, BASELINE = "robot_kohonen", "robot_dls"


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def diagnostics(ctl, plant, targets) -> dict:
    """Discretisation floor and the Theta mismatch of the first iteration (px)."""
    w = ctl.som.weights_.reshape(ctl.som.n_units, -1)
    scale = ctl.image_size / ctl.settings["controller"]["visual_weight"]
    r_px = w[:, :4] * scale                                    # visual prototypes in pixels
    floor, first, matched = [], [], []
    for px in targets.pixels:
        floor.append(min(pixel_error(r, px) for r in r_px))
        s0 = int(ctl.som.predict(ctl.sensory(px, plant.observe().joints)[None])[0])
        first.append(pixel_error(r_px[s0], px))
        reach = ctl.reach(plant, px)
        s1 = int(ctl.som.predict(ctl.sensory(px, reach.observations[-1].joints)[None])[0])
        matched.append(pixel_error(r_px[s1], px))
    return {"floor_px": floor, "first_winner_px": first, "final_winner_px": matched}


def simulate(args) -> dict:
    settings = load_settings(PRESET)
    settings["controller"]["n_steps"] = args.steps
    plant, gen = make_plant(settings, 0), make_targets(settings)
    test = gen.sample(args.targets, seed=10_000)
    eval_plant = make_plant(settings, 20_000)
    ctl = build_controller(settings, 0, plant, gen)
    checkpoints = sorted({0, *[s for s in (250, 500, 1000, 2000) if s < args.steps], args.steps})
    curve = {"steps": [], "mean_mm": [], "mean_px": [], "percent": [], "iterations": []}
    done = 0
    for target in checkpoints:
        while done < target:
            ctl.train_trial(plant, None, trial_rngs(0, done)[1])
            done += 1
        r = evaluate_controller(ctl, eval_plant, test)
        for key, val in (("steps", done), ("mean_mm", r["mean_mm"]), ("mean_px", r["mean_px"]),
                         ("percent", r["mean_percent_of_workspace"]), ("iterations", 1 + r["mean_corrections"])):
            curve[key].append(val)
        log(f"kohonen step {done}: {r['mean_mm']:.1f} mm = {r['mean_percent_of_workspace']:.1f} % of "
            f"{r['workspace_mm']:.0f} mm, {r['mean_px']:.1f} px, {1 + r['mean_corrections']:.1f} iterations")
    diag = diagnostics(ctl, eval_plant, test)
    log(f"discretisation floor {np.mean(diag['floor_px']):.1f} px; winner's r from target: first iteration "
        f"{np.mean(diag['first_winner_px']):.1f} px, final {np.mean(diag['final_winner_px']):.1f} px")
    dls_settings = load_settings(BASELINE)
    dls_plant = make_plant(dls_settings, 20_000)
    dls = evaluate_controller(build_controller(dls_settings, 0, dls_plant), dls_plant, test)
    log(f"DLS baseline: {dls['mean_px']:.2f} px, {dls['mean_mm']:.1f} mm")
    for p in (plant, gen, eval_plant, dls_plant):
        p.close()
    return {"curve": curve, "diagnostics": diag, "workspace_mm": test.workspace_size_mm(),
            "final_errors_px": r["errors_px"], "dls": {k: dls[k] for k in ("mean_px", "mean_mm", "median_px")},
            "shape": settings["controller"]["shape"], "n_targets": args.targets, "versions": versions()}


def plot(res: dict, trn: dict | None):
    """``trn``: Fig. 11's headline (:func:`fig11_positioning_error.headline`), or None."""
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    c = res["curve"]
    a.plot(c["steps"], c["mean_mm"], "o-", color="tab:purple", label=f"Kohonen map {res['shape'][0]}x{res['shape'][1]}")
    ws = res["workspace_mm"]
    a.axhline(0.12 * ws, color="tab:purple", ls=":", lw=1, label="12 % of the workspace (Schulten & Zeller, real arm)")
    if trn is not None:
        mm = trn["cooperation"]["mm_mean"]
        a.axhline(mm, color="tab:blue", ls="--", lw=1, label=f"TRN + Jacobians after {trn['steps']} steps ({mm:.1f} mm)")
    a.axhline(res["dls"]["mean_mm"], color="k", ls="--", lw=1,
              label=f"model-based DLS baseline ({res['dls']['mean_mm']:.1f} mm)")
    a.set_yscale("log")
    a.set_xlabel("exploration (learning) steps")
    a.set_ylabel("mean positioning error (mm)")
    sec = a.secondary_yaxis("right", functions=(lambda y: 100 * y / ws, lambda p: p * ws / 100))
    sec.set_ylabel("% of the workspace")
    a.legend(fontsize=7)
    a.grid(True, which="both", alpha=0.3)
    a.set_title("(a) Kohonen control against learning steps")
    d = res["diagnostics"]
    data = [d["floor_px"], d["first_winner_px"], d["final_winner_px"], res["final_errors_px"]]
    labels = ["nearest neuron's r\n(discretisation floor)", "winner's r, first\niteration (current Θ)",
              "winner's r, last\niteration", "reached error"]
    b.boxplot([np.array(x)[np.isfinite(x)] for x in data], showmeans=True)
    b.set_xticks(range(1, 5), labels, fontsize=8)
    b.set_ylabel("distance to the target (px)")
    b.set_title("(b) why: discretisation; two sensory spaces in one map", fontsize=10)
    b.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"Kohonen sensory-motor control (eqs. [4]-[10]) on the simulated SoftArm, "
                 f"{res['n_targets']} held-out targets; workspace {ws:.0f} mm", fontsize=10)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "50 steps, 3 targets")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--targets", type=int, default=20)
    ap.add_argument("--replot", action="store_true", help="draw from the figure's JSON")
    args = ap.parse_args(argv)
    if args.quick:
        args.steps, args.targets = 50, 3
    if args.replot:
        rec = load(NAME, args.out)
        if rec is None:
            raise SystemExit(f"{args.out / NAME}.json: nothing to replot; simulate first")
        res = {k: v for k, v in rec.items() if k not in ("figure", "image", "config", "seed", "backend",
                                                         "versions", "trn_reference", "simulated_with")}
        res["versions"] = rec.get("simulated_with", rec.get("versions"))
    else:
        res = simulate(args)
    fig11 = load("fig11_positioning_error", args.out)
    trn = None if fig11 is None else fig11["headline"]
    sim = {k: v for k, v in res.items() if k != "versions"}
    save(plot(res, trn), NAME, {"config": {"preset": PRESET, "baseline": BASELINE, "steps": res["curve"]["steps"][-1]},
                                "seed": 0, **sim, "simulated_with": res["versions"],
                                "trn_reference": None if trn is None else trn["cooperation"]}, args.out)
    log(f"wrote {args.out / NAME}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
