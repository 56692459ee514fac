"""Grasp demo (mechanics): move to the cylinder, orient the fingers, close, lift.

This is the *scripted* half of the seed's grasp task; the learned one is
``figures/fig_grasp_learned.py`` (docs/robot_learning.md, "Learned grasp").  Here the
cylinder's position is read
from the simulation's ground truth, the approach's joint angles come from inverse
kinematics on a kinematic copy of the model (the roll that puts the finger-closing
axis horizontal, across the vertical cylinder, is part of that IK), and a joint
servo on the encoders sets them through the muscle pressures (as
robot.controllers.dls).  The 5-DoF variable-compliance preset is used: with the
shoulder pitch held (3-/4-DoF presets) the cylinder is out of reach.

    python figures/fig_grasp_demo.py   # -> figures/output/grasp_demo.png, grasp_demo.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from robot.arm import SoftArm  # noqa: E402
from robot.controllers.grasp import JointServo  # noqa: E402

PRESET = ROOT / "scenes" / "softarm.toml"
GRASP_OFFSET = 0.09  # grasp centre between the fingers, along the gripper axis (m)


def grasp_ik(arm: SoftArm, centre: np.ndarray, q0: np.ndarray) -> tuple[np.ndarray, float]:
    """Joint angles placing the grasp centre at ``centre`` with the finger axis horizontal.

    Residuals: position (weighted 10), the finger-closing axis' vertical component (the
    roll), and a small pull of the gripper axis towards horizontal.  Returns (q, error m).
    """
    m = arm.model
    d = mujoco.MjData(m)
    d.qpos[:] = arm.data.qpos
    adr = arm._qpos_adr
    rng = np.array([m.jnt_range[j] for j in arm._joint_ids])
    gb = m.body("gripper").id

    def pose(q):
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        R = d.xmat[gb].reshape(3, 3)
        return d.xpos[gb] + R[:, 2] * GRASP_OFFSET, R

    def res(q):
        P, R = pose(q)
        return np.r_[(P - centre) * 10.0, R[2, 0], 0.3 * R[2, 2]]

    s = least_squares(res, np.clip(q0, rng[:, 0], rng[:, 1]), bounds=(rng[:, 0], rng[:, 1]))
    P, _ = pose(s.x)
    return s.x, float(np.linalg.norm(P - centre))


def servo(arm: SoftArm, q_star: np.ndarray, n: int = 10, settle: float = 3.0) -> np.ndarray:
    """Set all five joints to ``q_star`` through the pressures (integrating joint servo on the
    encoders, :class:`robot.controllers.grasp.JointServo`; one per arm, so that it continues
    from its last command, which holds gravity's offset)."""
    if getattr(arm, "_grasp_servo", None) is None:
        arm._grasp_servo = JointServo(arm)
    return arm._grasp_servo.move(q_star, n=n, settle=settle)


def cylinder_position(arm: SoftArm) -> np.ndarray:
    return arm.data.body("cylinder").xpos.copy()


def scripted_grasp(arm: SoftArm, target: np.ndarray, frames: list | None = None,
                   height: float = 0.085, lift: float = 0.08) -> dict:
    """Approach (above and behind, then in), close, lift; returns ground-truth numbers."""
    def snap(label):
        if frames is not None:
            frames.append((label, arm.observe()["images"][0]))

    r = np.hypot(*target[:2])
    out_dir = np.array([target[0] / r, target[1] / r, 0.0])
    grasp = np.array([target[0], target[1], height])
    z0 = cylinder_position(arm)[2]
    arm.open_gripper()
    q = arm.all_joint_angles()
    errors = {}
    for label, point in (("pre-grasp", grasp - 0.10 * out_dir + [0, 0, 0.05]),
                         ("approach", grasp - 0.10 * out_dir),
                         ("grasp", grasp)):
        q_star, err = grasp_ik(arm, point, q)
        errors[label] = err
        q = servo(arm, q_star)
        errors[label + "_cylinder_xyz"] = cylinder_position(arm).round(4).tolist()
        snap(label)
    arm.close_gripper()
    arm.settle(2.0, 1e-3)
    arm.step(1.0)
    snap("closed")
    q_star, errors["lift"] = grasp_ik(arm, grasp + [0, 0, lift], q)
    servo(arm, q_star)
    arm.step(1.0)
    snap("lifted")
    z1 = cylinder_position(arm)[2]
    return {"cylinder_lift_m": float(z1 - z0), "ik_error_m": errors,
            "finger_positions_m": arm.finger_positions().tolist(),
            "gripper_position_m": arm.gripper_position().tolist()}


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cortexsim.io import atomic_write_bytes, atomic_write_json, versions

    arm = SoftArm(PRESET)
    arm.reset(0)
    frames: list = []
    result = scripted_grasp(arm, cylinder_position(arm), frames)
    result.update(preset=str(PRESET.relative_to(ROOT)), seed=0, versions=versions())
    out = ROOT / "figures" / "output"
    fig, axes = plt.subplots(1, len(frames), figsize=(3.2 * len(frames), 2.8))
    for ax, (label, img) in zip(axes, frames):
        ax.imshow(img)
        ax.set_title(label, fontsize=10)
        ax.set_axis_off()
    fig.suptitle(f"scripted grasp (ground-truth target, IK + encoder servo): cylinder lifted "
                 f"{1000 * result['cylinder_lift_m']:.0f} mm", fontsize=11)
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    atomic_write_bytes(out / "grasp_demo.png", buf.getvalue())
    atomic_write_json(out / "grasp_demo.json", result)
    print(json.dumps({k: result[k] for k in ("cylinder_lift_m", "finger_positions_m")}, indent=1))
    print(f"wrote {out / 'grasp_demo.png'}")


if __name__ == "__main__":
    main()
