"""Path planning around an obstacle: the SoftArm does what the mouse of Schulten & Zeller's Fig. 2 does.

A block stands on the table in the middle of the 3-DoF arm's workspace
(``scenes/softarm_3dof_obstacle.toml``; hysteresis, creep and drift on).  The arm explores
with random pressure commands; a topology representing network learns the gripper positions
(camera coordinates) that were collision-free with the preset's clearance (contacts and
distances read from MuJoCo, :mod:`cortexsim.robot.free_space`).  For pairs of free resting
poses (where the drift-free arm settles for random commands) whose straight line crosses the block, the arm reaches the target (1) directly and (2) along
the shortest path on the learned graph (:mod:`cortexsim.robot.path_planning`), both with the
model-based DLS controller from the same state.  Counted: movements that touched the block
(every physics step checked), the final error seen by the cameras (px), and the gripper's
path length against the shortest collision-free path on a fine joint grid.

    python figures/fig_path_planning.py [--seed 0] [--pairs 20] [--commands 1200] [--units 300] [--poses 300]
                                       [--quick] [--out DIR]
"""

from __future__ import annotations

import time
import tomllib

import numpy as np

from cortexsim.catalog import SCENES_DIR
from cortexsim.robot.controllers import load_settings
from cortexsim.robot.controllers.dls import DLSController
from cortexsim.robot.controllers.settings import command_box, pressure_box
from cortexsim.robot.free_space import (JointGrid, explore, learn_free_space, reference_shortest_path,
                                        resting_poses, stereo_projection)
from cortexsim.robot.path_planning import (FollowSettings, PathFollower, WatchedPlant, occluded, plan_waypoints,
                                           segment_crosses_box, summarize_pairs)
from cortexsim.robot.targets import BORDER_MARGIN_PX
from cortexsim.viz.figure_output import figure_name, figure_parser, save

NAME = figure_name(__file__)
ARM_PRESET = "softarm_3dof_obstacle.toml"
HOLD_TIME, SAMPLE_TIME = 0.6, 0.03   # s: each random command held, sampling period
GRID_STEP = 0.025                    # rad: the reference's joint grid
MIN_PAIR_DISTANCE = 0.12             # m between start and target
IK_REACH = 0.002                     # m: a pose the IK reaches this close at the arm's rest pitch


def ik_residual(arm, ctl: DLSController, point: np.ndarray) -> float:
    """How far (m) the DLS controller's IK, from ``arm``'s pose, leaves the gripper from ``point``."""
    from cortexsim.robot.kinematics import ArmKinematics
    kin = ArmKinematics(arm, arm.driven_joints)
    kin.set(ctl.solve_ik(arm, point))
    return float(np.linalg.norm(kin.data.site_xpos[arm.model.site("gripper_site").id] - point))


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def dls_settings() -> dict:
    """The DLS baseline's preset (robot_dls.toml) on the obstacle scene's arm."""
    raw = tomllib.loads((SCENES_DIR / "robot_dls.toml").read_text())
    raw["arm"]["preset"] = ARM_PRESET
    return load_settings(raw)


def choose_pairs(plant: WatchedPlant, ctl: DLSController, poses, clearance: float, n: int,
                 rng: np.random.Generator) -> list:
    """``n`` (start, target) indices of resting poses: free with the clearance, seen by both
    cameras, reachable (the IK from the reset arm's pose, whose held shoulder pitch sits where
    hysteresis left it, within IK_REACH: the drift-free arm rests at another pitch, and the thin
    shell of the 3-DoF workspace moves with it), at least MIN_PAIR_DISTANCE apart, their
    straight segment through the obstacle."""
    arm = plant.arm
    w, h = plant.image_size
    px = poses.pixels
    inside = np.all(np.isfinite(px), axis=1) & np.all(px[:, 0::2] > BORDER_MARGIN_PX, axis=1) \
        & np.all(px[:, 0::2] < w - BORDER_MARGIN_PX, axis=1) & np.all(px[:, 1::2] > BORDER_MARGIN_PX, axis=1) \
        & np.all(px[:, 1::2] < h - BORDER_MARGIN_PX, axis=1)
    ok = inside & (poses.distance >= clearance)
    ok &= np.array([not occluded(arm, p) for p in poses.positions])
    ok &= np.array([ik_residual(arm, ctl, p) <= IK_REACH for p in poses.positions])
    candidates = np.flatnonzero(ok)
    geom = arm.contacts.obstacle
    crossing = [(int(a), int(b)) for a in candidates for b in candidates
                if a != b and np.linalg.norm(poses.positions[a] - poses.positions[b]) >= MIN_PAIR_DISTANCE
                and segment_crosses_box(arm.model, arm.data, geom, poses.positions[a], poses.positions[b])]
    order = rng.permutation(len(crossing))
    return [crossing[i] for i in order[:n]], int(len(candidates))


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "150 commands, 60 units, 3 pairs")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--commands", type=int, default=1200, help="random exploration commands")
    ap.add_argument("--units", type=int, default=300)
    ap.add_argument("--poses", type=int, default=300, help="resting poses the pairs are drawn from")
    args = ap.parse_args(argv)
    if args.quick:
        args.commands, args.units, args.pairs, args.poses = 150, 60, 3, 60
    t_start = time.time()
    settings = dls_settings()
    clearance = settings["arm_preset"]["obstacle"]["clearance"]
    plant = WatchedPlant(settings["arm_preset"], command_box(settings), seed=args.seed,
                         settle_time=settings["workspace"]["settle_time"],
                         settle_tolerance=settings["workspace"]["settle_tolerance"])
    arm = plant.arm
    rng = np.random.default_rng([args.seed, 50])
    log(f"exploring: {args.commands} random commands of {HOLD_TIME} s")
    exp = explore(arm, pressure_box(settings), args.commands, HOLD_TIME, SAMPLE_TIME, rng)
    free = exp.free(clearance)
    log(f"{len(free)} samples, {int(free.sum())} free (clearance {clearance * 1000:.0f} mm), "
        f"{int(exp.touched.sum())} touching")
    trn = learn_free_space(exp.pixels[free], args.units, 3, args.seed)
    units, edges = trn.cluster_centers_.astype(np.float64), trn.edges_
    log(f"TRN: {args.units} units, {len(edges)} edges")

    driven = [list(("shoulder_yaw", "shoulder_pitch", "elbow", "wrist", "gripper_roll")).index(n)
              for n in arm.driven_joints]
    ranges = np.stack([exp.joints[:, driven].min(0), exp.joints[:, driven].max(0)], axis=1)
    grid = JointGrid(arm, ranges, GRID_STEP if not args.quick else 0.08, exp.joints.mean(axis=0))
    log(f"reference grid {grid.shape}, {np.mean(grid.distance <= 0):.0%} in collision")
    follow = FollowSettings()
    ctl = DLSController(settings)
    follower = PathFollower(ctl, plant, follow)
    poses = resting_poses(settings["arm_preset"], pressure_box(settings), args.poses,
                          np.random.default_rng([args.seed, 51]))
    arm.reset(args.seed)
    pairs, n_candidates = choose_pairs(plant, ctl, poses, clearance, args.pairs,
                                       np.random.default_rng([args.seed, 52]))
    log(f"{len(poses.positions)} resting poses, {n_candidates} free, seen and reachable; "
        f"{len(pairs)} start/target pairs across the obstacle")
    if not pairs:
        raise SystemExit("no start/target pair crosses the obstacle: explore more (--poses)")
    records, example = [], None
    dt = arm.model.opt.timestep
    for k, (a, b) in enumerate(pairs):
        arm.reset(args.seed + k)
        follower.last_command = np.zeros(plant.n_outputs)
        start_obs = plant.observe()
        # get to the start along the graph (not counted)
        to_start = plan_waypoints(units, edges, start_obs.pixels if start_obs.visible else poses.pixels[a],
                                  poses.pixels[a], follow.max_step, follow.deviation)
        follower.reach(poses.pixels[a], poses.positions[a], to_start)
        snap = follower.snapshot()
        p_start, q_start = arm.gripper_position(), arm.driven_encoder_angles()
        start_px = plant.observe().pixels
        direct = follower.reach(poses.pixels[b], poses.positions[b])
        follower.restore(snap)
        waypoints = plan_waypoints(units, edges, start_px if np.all(np.isfinite(start_px)) else poses.pixels[a],
                                   poses.pixels[b], follow.max_step, follow.deviation)
        planned = follower.reach(poses.pixels[b], poses.positions[b], waypoints)
        ref = reference_shortest_path(grid, q_start, p_start, poses.joints[b, driven], poses.positions[b])
        rec = {"start": p_start.tolist(), "target": poses.positions[b].tolist(),
               "straight_mm": float(np.linalg.norm(poses.positions[b] - p_start) * 1000),
               "direct_collided": direct.collided, "direct_contact_s": direct.contact_steps * dt,
               "direct_final_px": direct.final_px, "direct_path_mm": direct.path_m * 1000,
               "planned_collided": planned.collided, "planned_contact_s": planned.contact_steps * dt,
               "planned_final_px": planned.final_px, "planned_path_mm": planned.path_m * 1000,
               "planned_final_mm": float(np.linalg.norm(arm.gripper_position() - poses.positions[b]) * 1000),
               "n_waypoints": int(len(waypoints)), "reference_path_mm": ref * 1000}
        records.append(rec)
        if example is None and direct.collided and not planned.collided:
            example = (rec, direct, planned, arm.cameras.render(arm.data))
        log(f"pair {k}: direct {'HIT' if direct.collided else 'free'} {direct.final_px:.2f} px, planned "
            f"{'HIT' if planned.collided else 'free'} {planned.final_px:.2f} px, {len(waypoints)} waypoints, "
            f"path {rec['planned_path_mm']:.0f} mm vs reference {rec['reference_path_mm']:.0f} mm")
    if example is None and records:
        example = (records[-1], direct, planned, arm.cameras.render(arm.data))
    numbers = summarize_pairs(records)
    log(f"collisions direct {numbers['collisions_direct']}/{len(records)}, planned "
        f"{numbers['collisions_planned']}/{len(records)}; final {numbers['mean_final_px']:.2f} px; "
        f"path ratio {numbers['path_length_ratio']:.3f}")
    fig = draw(example, units, edges, arm, numbers, records)
    config = {"arm_preset": ARM_PRESET, "controller": "dls (scenes/robot_dls.toml)", "commands": args.commands,
              "hold_time_s": HOLD_TIME, "sample_time_s": SAMPLE_TIME, "units": args.units,
              "clearance_m": clearance, "grid_step_rad": grid.step, "follow": follow.__dict__,
              "min_pair_distance_m": MIN_PAIR_DISTANCE, "resting_poses": args.poses}
    save(fig, NAME, {"config": config, "seed": args.seed, **numbers,
                     "n_samples": int(len(free)), "n_free_samples": int(free.sum()), "n_edges": int(len(edges)),
                     "n_candidate_poses": n_candidates,
                     "wall_time_s": round(time.time() - t_start, 1), "pairs": records}, args.out)
    plant.close()
    print(f"wrote {args.out / NAME}.png")
    return 0


def draw(example, units, edges, arm, numbers, records):
    import matplotlib.pyplot as plt

    rec, direct, planned, images = example
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), gridspec_kw={"width_ratios": [1, 1, 0.8]})
    for cam in range(2):
        ax = axes[cam]
        ax.imshow(images[cam])
        u, v = 2 * cam, 2 * cam + 1
        seg = units[edges]
        ax.plot(seg[:, :, u].T, seg[:, :, v].T, color="white", lw=0.3, alpha=0.6)
        ax.plot(units[:, u], units[:, v], ".", color="k", ms=1.5)
        for mv, colour, label in ((direct, "tab:blue", "direct reach"), (planned, "tab:orange", "planned reach")):
            trail = stereo_projection(arm, mv.trail)
            ax.plot(trail[:, u], trail[:, v], color=colour, lw=1.6, label=label)
        wp = planned.waypoints
        ax.plot(wp[:, u], wp[:, v], "o", color="yellow", ms=3, mec="k", mew=0.4, label="waypoints")
        s, t = stereo_projection(arm, np.array([rec["start"], rec["target"]]))
        ax.plot(s[u], s[v], "s", color="tab:green", ms=7, label="start")
        ax.plot(t[u], t[v], "o", mfc="none", mec="red", mew=2, ms=9, label="target")
        height, width = images[cam].shape[:2]
        ax.set_xlim(0, width)           # trails that leave the picture are cut at its edge
        ax.set_ylim(height, 0)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"camera {'left' if cam == 0 else 'right'}: learned graph ({len(units)} units), one pair",
                     fontsize=10)
    axes[0].legend(loc="lower left", fontsize=7)
    ax = axes[2]
    n = len(records)
    x = np.arange(n)
    ax.bar(x - 0.2, [r["direct_contact_s"] for r in records], 0.4, color="tab:blue",
           label=f"direct: {numbers['collisions_direct']}/{n} touched")
    ax.bar(x + 0.2, [r["planned_contact_s"] for r in records], 0.4, color="tab:orange",
           label=f"planned: {numbers['collisions_planned']}/{n} touched")
    ax.set_xlabel("start/target pair")
    ax.set_xticks(x[::2])
    ax.set_ylabel("time in contact with the block (s)")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"planned: final {numbers['mean_final_px']:.2f} px, path {numbers['path_length_ratio']:.2f}x "
                 f"the shortest free path\n(direct reaches: blue, planned: orange)", fontsize=10)
    fig.tight_layout()
    return fig


if __name__ == "__main__":
    raise SystemExit(main())
