"""Grasp mechanics: fingers close on the cylinder and hold it off the table (scripted approach)."""

import numpy as np

from cortexsim.robot.arm import SoftArm
from cortexsim.robot.scene import SCENES_DIR
from cortexsim.robot.scripted_grasp import SCRIPTED_GRASP_PRESET, cylinder_position, scripted_grasp


def test_fingers_open_and_close_without_object():
    arm = SoftArm(SCENES_DIR / "softarm.toml")
    arm.open_gripper()
    arm.step(0.5)
    assert np.allclose(arm.finger_positions(), SoftArm.GRIP_OPEN, atol=1e-3)
    arm.close_gripper()
    arm.step(0.5)
    assert np.allclose(arm.finger_positions(), SoftArm.GRIP_CLOSED, atol=1e-3)
    arm.reset(0)
    assert np.allclose(arm.finger_positions(), 0.0, atol=1e-3)


def test_4dof_preset_loads():
    arm = SoftArm(SCENES_DIR / "softarm_4dof.toml")
    assert arm.driven_joints == ("shoulder_yaw", "elbow", "wrist", "gripper_roll")


def test_scripted_grasp_lifts_cylinder():
    arm = SoftArm(SCRIPTED_GRASP_PRESET)
    arm.reset(0)
    result = scripted_grasp(arm, cylinder_position(arm), lift=0.08)
    assert result["cylinder_lift_m"] > 0.05
    assert min(result["finger_positions_m"]) > SoftArm.GRIP_CLOSED + 0.005  # stopped on the cylinder
