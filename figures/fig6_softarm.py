"""Fig. 6 companion: the simulated SoftArm seen by its two cameras, gripper detected.

Renders two poses (neutral and after a pressure command) from both cameras
through the JPEG/colour-threshold/centre-of-mass pipeline of Schulten & Zeller's
Fig. 9 and marks the detected gripper (+) and the analytic pinhole projection of
the marker (o).  Writes ``<out>/fig6_softarm.png`` and its JSON record (the
detections).  Run: ``python figures/fig6_softarm.py [--preset P] [--seed S] [--quick] [--out DIR]``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from cortexsim.robot import SoftArm  # chooses MUJOCO_GL before mujoco renders

import matplotlib.pyplot as plt  # noqa: E402  (after MUJOCO_GL is set)
import numpy as np  # noqa: E402

from cortexsim.robot.cameras import project_sphere_centroid  # noqa: E402
from cortexsim.robot.scene import DEFAULT_PRESET  # noqa: E402
from cortexsim.viz.figure_output import figure_name, figure_parser, save  # noqa: E402

NAME = figure_name(__file__)
SETTLE_S = 8.0


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "1 s of settling instead of 8")
    ap.add_argument("--preset", default=str(DEFAULT_PRESET))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    settle = 1.0 if args.quick else SETTLE_S

    arm = SoftArm(args.preset)
    arm.reset(args.seed)
    n = len(arm.driven_joints)
    poses = [("neutral pressures", None)]
    diff = np.zeros(n)
    diff[:3] = (1.5, -1.0, 1.0)
    poses.append((f"after dp = {np.round(diff, 1).tolist()} bar", diff))

    fig, axes = plt.subplots(len(poses), 2, figsize=(8.4, 3.3 * len(poses)), constrained_layout=True)
    records = []
    for row, (label, d) in enumerate(poses):
        if d is not None:
            arm.command(None if arm.fixed_compliance else np.full(n, 3.0), d)
            arm.settle(settle)
        obs = arm.observe()
        cams = arm.cameras
        for col, (cam_id, name) in enumerate(zip(cams.ids, cams.names)):
            ax = axes[row, col]
            ax.imshow(obs["images"][col], extent=(0, cams.width, cams.height, 0))
            u, v = obs["gripper_px"][2 * col:2 * col + 2]
            truth = project_sphere_centroid(arm.model, arm.data, cam_id, arm.gripper_position(),
                                            arm.marker_radius, cams.width, cams.height)
            ax.plot(*truth, "o", mfc="none", mec="yellow", ms=12, label="pinhole projection")
            if np.isfinite(u):
                ax.plot(u, v, "+", color="lime", ms=14, mew=1.5, label="detected (red blob centroid)")
                err = float(np.hypot(u - truth[0], v - truth[1]))
                ax.set_title(f"{name}, {label}\n(u, v) = ({u:.1f}, {v:.1f}) px, |error| = {err:.2f} px",
                             fontsize=8)
            else:
                err = None
                ax.set_title(f"{name}, {label}\ngripper not visible", fontsize=8)
            ax.set_xlabel("u (px, right)", fontsize=7)
            ax.set_ylabel("v (px, down)", fontsize=7)
            ax.tick_params(labelsize=6)
            records.append({"pose": label, "camera": name, "detected": [u, v], "projected": truth.tolist(),
                            "error_px": err})
        if row == 0:
            axes[0, 0].legend(fontsize=6, loc="lower left")
    fig.suptitle("Simulated SoftArm from its two cameras (cf. Schulten & Zeller Figs. 6, 8, 9)", fontsize=10)
    import cv2
    import mujoco

    save(fig, NAME, {"config": {"preset": str(Path(args.preset).resolve()), "settle_s": settle},
                     "seed": args.seed, "arch": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "")},
                     "detections": records, "rendering": {"mujoco": mujoco.__version__, "opencv": cv2.__version__}},
         args.out, dpi=130)
    arm.close()
    print(f"wrote {args.out / NAME}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
