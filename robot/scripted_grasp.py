"""The scripted grasp (mechanics): move to the cylinder, orient the fingers, close, lift.

The *scripted* half of the grasp task, with every answer given: the cylinder's position is
read from the simulation's ground truth, the approach's joint angles come from inverse
kinematics on a kinematic copy of the model
(:meth:`cortexsim.robot.kinematics.ArmKinematics.horizontal_grasp_pose`: the roll that puts
the finger-closing axis horizontal, across the standing cylinder, is part of that IK), and
the integrating joint servo on the encoders (:class:`cortexsim.robot.servo.JointServo`) sets
them through the muscle pressures.  It shows that the simulated gripper can hold a 0.25 kg
cylinder; the *learned* grasp is :mod:`cortexsim.robot.controllers.grasp`.  The 5-DoF
variable-compliance preset is used: with the shoulder pitch held (3-/4-DoF presets) the
cylinder is out of reach.  Figure: ``figures/fig_grasp_demo.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .arm import SoftArm
from .kinematics import ArmKinematics
from .scene import SCENES_DIR
from .servo import JointServo

#: The preset of the scripted grasp: all five DoFs driven, a standing cylinder on the table.
SCRIPTED_GRASP_PRESET = SCENES_DIR / "softarm.toml"


def cylinder_position(arm: SoftArm) -> np.ndarray:
    """Ground truth: the cylinder's centre (m)."""
    return arm.data.body("cylinder").xpos.copy()


def scripted_grasp(arm: SoftArm, target: np.ndarray, frames: list | None = None, height: float = 0.085,
                   lift: float = 0.08, servo: JointServo | None = None) -> dict[str, Any]:
    """Approach ``target`` (above and behind, then in), close, lift; returns ground-truth numbers.

    The grasp centre goes to ``target``'s (x, y) at ``height`` (m): first 10 cm behind it
    (away from the base) and 5 cm higher, then 10 cm behind, then on it, so that the open
    fingers come from the side; after closing it rises by ``lift``.  ``frames``: if a list,
    (label, left camera frame) pairs are appended.  ``servo``: the arm's servo if it has
    moved before (it continues from its last command, which holds gravity's offset); a new
    one otherwise.

    Returns ``cylinder_lift_m`` (the cylinder's rise), ``ik_error_m`` (each stage's IK
    residual and the cylinder's position after it), ``finger_positions_m`` and
    ``gripper_position_m``.
    """
    def snap(label: str) -> None:
        if frames is not None:
            frames.append((label, arm.observe()["images"][0]))

    servo = JointServo(arm) if servo is None else servo
    r = np.hypot(*target[:2])
    out_dir = np.array([target[0] / r, target[1] / r, 0.0])
    grasp = np.array([target[0], target[1], height])
    z0 = cylinder_position(arm)[2]
    arm.open_gripper()
    q = arm.encoder_angles()
    errors: dict[str, Any] = {}
    for label, point in (("pre-grasp", grasp - 0.10 * out_dir + [0, 0, 0.05]),
                         ("approach", grasp - 0.10 * out_dir),
                         ("grasp", grasp)):
        q_star, err = ArmKinematics(arm).horizontal_grasp_pose(point, q)
        errors[label] = err
        q = servo.move(q_star)
        errors[label + "_cylinder_xyz"] = cylinder_position(arm).round(4).tolist()
        snap(label)
    arm.close_gripper()
    arm.settle(2.0, 1e-3)
    arm.step(1.0)
    snap("closed")
    q_star, errors["lift"] = ArmKinematics(arm).horizontal_grasp_pose(grasp + [0, 0, lift], q)
    servo.move(q_star)
    arm.step(1.0)
    snap("lifted")
    z1 = cylinder_position(arm)[2]
    return {"cylinder_lift_m": float(z1 - z0), "ik_error_m": errors,
            "finger_positions_m": arm.finger_positions().tolist(),
            "gripper_position_m": arm.gripper_position().tolist()}
