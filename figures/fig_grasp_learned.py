"""A learned grasp (Sarkar & Schulten 1995): see the bar, move above it, orient, close, lift.

The controller (:class:`cortexsim.robot.controllers.grasp.GraspController`; the task,
:mod:`cortexsim.robot.grasp_task`) is a
LocalLinearMap over the camera space of the *object* (the blue bar's centroid in
both cameras) with per-unit joint set-points and Jacobians and a further 1-D output
per unit, the gripper roll, a linear function of the bar's seen orientation (the
blob's principal axis in each camera).  It learns by placing and looking
(docs/robot_learning.md, "Learned grasp").  Held-out bar poses are new random
positions and yaws on the table; the bar is seen by the blue threshold only.

(a) orientation error (deg, finger-closing axis against the bar's cross axis) of the
    planned grasp on the held-out poses against the number of learning trials, per seed;
(b) grasp-centre error (mm, horizontal, against the bar's centre), same;
(c) the frames of one learned grasp (left camera, cropped); in (b)'s title the success
    rate of full-physics grasps (pressures, creep, hysteresis, drift, contacts) of the
    trained maps, of seed 0's map with its roll output zeroed, and of an untrained map.

Writes ``<out>/fig_grasp_learned.png`` and its record ``fig_grasp_learned.json`` (the
learning curves and every full-physics grasp).

    python figures/fig_grasp_learned.py [--trials 800] [--seeds 2] [--grasps 20] [--quick] [--out DIR]
    # -> figures/output/fig_grasp_learned.png, fig_grasp_learned.json
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import asdict
from pathlib import Path

from cortexsim.robot.arm import SoftArm  # chooses MUJOCO_GL before mujoco renders

import matplotlib.pyplot as plt  # noqa: E402  (after MUJOCO_GL is set)
import numpy as np  # noqa: E402

from cortexsim.robot.controllers.grasp import GraspController, PostureGenerator  # noqa: E402
from cortexsim.robot.grasp_task import evaluate_kinematic, run_grasp, sample_object_pose  # noqa: E402
from cortexsim.viz.figure_output import figure_name, figure_parser, save  # noqa: E402

NAME = figure_name(__file__)
ROOT = Path(__file__).resolve().parent.parent
PRESET = ROOT / "scenes" / "softarm_grasp.toml"
HELD_OUT_SEED = 777    # held-out bar poses: default_rng([777, i]); training uses default_rng(seed)
CHECKPOINTS = (0, 10, 25, 50, 100, 200, 400, 800)


def held_out_poses(n: int) -> list:
    """The held-out bar poses (never seen in training)."""
    return [sample_object_pose(np.random.default_rng([HELD_OUT_SEED, i])) for i in range(n)]


def train_curve(arm: SoftArm, seed: int, trials: int, poses: list, n_units: int = 60
                ) -> tuple[GraspController, dict]:
    """Train one controller, evaluating the planned grasps (kinematically) at checkpoints."""
    ctrl = GraspController(n_units=n_units, n_steps=trials, seed=seed)
    rng = np.random.default_rng(seed)
    ctrl.initialize(arm, rng)
    gen = PostureGenerator(arm)
    curve = {"trials": [], "orientation_error_deg": [], "position_error_mm": [], "unseen": 0}
    marks = sorted({c for c in CHECKPOINTS if c <= trials} | {trials})
    done = 0
    for mark in marks:
        while done < mark:
            curve["unseen"] += int(not ctrl.train_trial(arm, rng, gen))
            done += 1
        ev = evaluate_kinematic(ctrl, arm, poses, gen)
        curve["trials"].append(mark)
        curve["orientation_error_deg"].append(ev["mean_orientation_error_deg"])
        curve["position_error_mm"].append(ev["mean_position_error_mm"])
        if mark == 0:
            curve["untrained"] = ev
        print(f"seed {seed} trials {mark:4d}: orientation {ev['mean_orientation_error_deg']:.2f} deg, "
              f"grasp centre {ev['mean_position_error_mm']:.2f} mm", flush=True)
    curve["final"] = ev
    return ctrl, curve


def grasp_trials(ctrl: GraspController, arm: SoftArm, poses: list, label: str, frames_of: int | None = None
                 ) -> tuple[dict, list]:
    """Full-physics grasps of every held-out pose; frames of pose index ``frames_of``."""
    results, frames = [], []
    for i, pose in enumerate(poses):
        res = run_grasp(ctrl, arm, pose, seed=i, frames=frames if i == frames_of else None)
        results.append(asdict(res))
        print(f"{label} grasp {i:2d}: lift {1000 * res.lift_m:5.1f} mm, success {res.success}, "
              f"orientation {res.orientation_error_deg:5.1f} deg, centre {res.position_error_mm:5.1f} mm",
              flush=True)
    ok = [r["success"] for r in results]
    summary = {"success_rate": float(np.mean(ok)), "n": len(ok),
               "mean_lift_mm": float(1000 * np.mean([r["lift_m"] for r in results])),
               "mean_orientation_error_deg": float(np.nanmean([r["orientation_error_deg"] for r in results])),
               "mean_position_error_mm": float(np.nanmean([r["position_error_mm"] for r in results])),
               "grasps": results}
    return summary, frames


def _crop_box(frames: list, half: tuple[int, int] = (60, 80)) -> tuple[slice, slice]:
    """A window around the bar as seen in the first frame (for the frame strip)."""
    from cortexsim.robot.vision import locate_object

    if not frames:
        return (slice(None), slice(None))
    img = frames[0][1]
    det = locate_object(img)
    h, w = img.shape[:2]
    if not det.visible:
        return (slice(None), slice(None))
    r0 = int(np.clip(det.v - half[0] - 20, 0, h - 2 * half[0]))
    c0 = int(np.clip(det.u - half[1], 0, w - 2 * half[1]))
    return (slice(r0, r0 + 2 * half[0]), slice(c0, c0 + 2 * half[1]))


QUICK = {"trials": 100, "seeds": 1, "grasps": 4}


def main(argv: list[str] | None = None) -> int:
    """Train, evaluate and grasp (see the module's docstring); writes the figure and its numbers."""
    ap = figure_parser(__file__, __doc__, "100 trials, 1 seed, 4 held-out poses (grasps)")
    ap.add_argument("--trials", type=int, default=800, help="learning trials per seed")
    ap.add_argument("--seeds", type=int, default=2, help="training seeds 0 .. SEEDS-1")
    ap.add_argument("--grasps", type=int, default=20, help="held-out bar poses (kinematic checks and grasps)")
    ap.add_argument("--units", type=int, default=60)
    args = ap.parse_args(argv)
    if args.quick:
        for k, v in QUICK.items():
            setattr(args, k, v)
    for name in ("trials", "seeds", "grasps", "units"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} must be >= 1")

    t0 = time.time()
    arm = SoftArm(PRESET)
    poses = held_out_poses(args.grasps)
    curves, ctrls = [], []
    for seed in range(args.seeds):
        ctrl, curve = train_curve(arm, seed, args.trials, poses, args.units)
        curves.append(curve)
        ctrls.append(ctrl)
    trained_all = []
    for seed, ctrl in enumerate(ctrls):
        summary, f = grasp_trials(ctrl, arm, poses, f"trained seed {seed}", frames_of=0 if seed == 0 else None)
        trained_all.append(summary)
        if seed == 0:
            frames = f
    # Ablation: the same trained positions, the roll output zeroed (fingers at roll 0).
    state = ctrls[0].get_state()
    state["aux_theta"] = np.zeros_like(state["aux_theta"])
    state["aux_grad"] = np.zeros_like(state["aux_grad"])
    no_roll_ctrl = GraspController(n_units=args.units, n_steps=args.trials, seed=0)
    no_roll_ctrl.set_state(state)
    no_roll, _ = grasp_trials(no_roll_ctrl, arm, poses, "roll 0")
    untrained_ctrl = GraspController(n_units=args.units, n_steps=args.trials, seed=0)
    untrained_ctrl.initialize(arm, np.random.default_rng(0))
    untrained, _ = grasp_trials(untrained_ctrl, arm, poses, "untrained")

    result = {"preset": str(PRESET.relative_to(ROOT)), "trials": args.trials, "seeds": args.seeds,
              "n_units": args.units, "held_out_seed": HELD_OUT_SEED, "n_held_out": len(poses),
              "curves": curves, "grasps_trained": trained_all, "grasps_trained_roll_zeroed": no_roll,
              "grasps_untrained": untrained,
              "wall_s": time.time() - t0}

    fig = plt.figure(figsize=(15, 7.2))
    gs = fig.add_gridspec(2, len(frames) or 1, height_ratios=[1.15, 1])
    half = max(1, len(frames) // 2)
    ax_o = fig.add_subplot(gs[0, :half])
    ax_p = fig.add_subplot(gs[0, half:])
    for seed, c in enumerate(curves):
        x = np.maximum(c["trials"], 1)
        ax_o.plot(x, c["orientation_error_deg"], "o-", label=f"seed {seed}")
        ax_p.plot(x, c["position_error_mm"], "o-", label=f"seed {seed}")
    for ax, what in ((ax_o, "orientation error (deg)"), (ax_p, "grasp-centre error (mm)")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("learning trials (0 plotted at 1)")
        ax.set_ylabel(what)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    ax_o.set_title(f"(a) roll output, {len(poses)} held-out bar poses (planned grasp)", fontsize=10)
    rates = " / ".join(f"{100 * t['success_rate']:.0f}" for t in trained_all)
    ax_p.set_title(f"(b) position outputs.  Full-physics grasps of the {len(poses)} poses: trained {rates} %,\n"
                   f"trained with roll zeroed {100 * no_roll['success_rate']:.0f} %, untrained "
                   f"{100 * untrained['success_rate']:.0f} %", fontsize=10)
    crop = _crop_box(frames)
    for k, (label, img) in enumerate(frames):
        ax = fig.add_subplot(gs[1, k])
        ax.imshow(img[crop])
        ax.set_title(label, fontsize=9)
        ax.set_axis_off()
    fig.suptitle(f"learned grasp: LocalLinearMap ({args.units} units) over the bar's camera coordinates, "
                 f"roll from its seen orientation; {args.trials} place-and-look trials", fontsize=11)
    import cv2
    import mujoco

    config = {"preset": result["preset"], "trials": args.trials, "seeds": args.seeds, "grasps": args.grasps,
              "n_units": args.units, "held_out_seed": HELD_OUT_SEED, "checkpoints": list(CHECKPOINTS),
              "quick": args.quick}
    save(fig, NAME, {"config": config,
                     "seed": {"training": list(range(args.seeds)), "held_out_poses": f"[{HELD_OUT_SEED}, i]",
                              "grasp": "i (pose index)", "untrained_and_roll_zeroed": 0},
                     "arch": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "")},
                     **result, "rendering": {"mujoco": mujoco.__version__, "opencv": cv2.__version__}},
         args.out, dpi=100, bbox_inches="tight")
    print(json.dumps({"success_rate_trained": [t["success_rate"] for t in trained_all],
                      "success_rate_roll_zeroed": no_roll["success_rate"],
                      "success_rate_untrained": untrained["success_rate"],
                      "orientation_error_deg": [c["orientation_error_deg"] for c in curves],
                      "position_error_mm": [c["position_error_mm"] for c in curves],
                      "wall_s": round(result["wall_s"], 1)}, indent=1))
    print(f"wrote {args.out / NAME}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
