"""Grasp demo (mechanics): move to the cylinder, orient the fingers, close, lift.

The *scripted* half of the grasp task (:mod:`cortexsim.robot.scripted_grasp`: ground-truth
target, inverse kinematics, encoder servo); the learned one is
``figures/fig_grasp_learned.py`` (docs/robot_learning.md, "Learned grasp").  The frames are
the left camera's after each stage.  Writes ``<out>/fig_grasp_demo.png`` and its record
``fig_grasp_demo.json`` (the cylinder's lift, IK errors, finger and gripper positions).

    python figures/fig_grasp_demo.py [--quick] [--out DIR]   # -> figures/output/fig_grasp_demo.png, .json

The grasp is cheap (seconds): ``--quick`` runs the same grasp, only into a temporary folder.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from cortexsim.robot.arm import SoftArm  # chooses MUJOCO_GL before mujoco renders

import matplotlib.pyplot as plt  # noqa: E402  (after MUJOCO_GL is set)

from cortexsim.robot.scripted_grasp import SCRIPTED_GRASP_PRESET, cylinder_position, scripted_grasp  # noqa: E402
from cortexsim.viz.figure_output import figure_name, figure_parser, save  # noqa: E402

NAME = figure_name(__file__)
ROOT = Path(__file__).resolve().parent.parent
PRESET = SCRIPTED_GRASP_PRESET
SEED = 0   # the arm's drift seed


def main(argv: list[str] | None = None) -> int:
    """Run the scripted grasp on the 5-DoF preset (drift seed 0) and write the frame strip and numbers."""
    ap = figure_parser(__file__, __doc__, "nothing to shrink (the grasp takes seconds): the same run, "
                                          "into a temporary folder")
    args = ap.parse_args(argv)

    arm = SoftArm(PRESET)
    arm.reset(SEED)
    frames: list = []
    result = scripted_grasp(arm, cylinder_position(arm), frames)
    arm.close()
    preset = Path(PRESET).resolve()
    rel = str(preset.relative_to(ROOT)) if preset.is_relative_to(ROOT) else str(preset)
    fig, axes = plt.subplots(1, len(frames), figsize=(3.2 * len(frames), 2.8))
    for ax, (label, img) in zip(axes, frames):
        ax.imshow(img)
        ax.set_title(label, fontsize=10)
        ax.set_axis_off()
    fig.suptitle(f"scripted grasp (ground-truth target, IK + encoder servo): cylinder lifted "
                 f"{1000 * result['cylinder_lift_m']:.0f} mm", fontsize=11)
    import cv2
    import mujoco

    save(fig, NAME, {"config": {"preset": rel}, "seed": SEED,
                     "arch": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "")},
                     **result, "preset": rel,
                     "rendering": {"mujoco": mujoco.__version__, "opencv": cv2.__version__}},
         args.out, dpi=110, bbox_inches="tight")
    print(json.dumps({k: result[k] for k in ("cylinder_lift_m", "finger_positions_m")}, indent=1))
    print(f"wrote {args.out / NAME}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
