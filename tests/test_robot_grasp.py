"""Grasp mechanics: fingers close on the cylinder and hold it off the table (scripted approach)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from robot.arm import SoftArm
from robot.scene import SCENES_DIR

ROOT = Path(__file__).resolve().parent.parent


def _demo():
    spec = importlib.util.spec_from_file_location("fig_grasp_demo", ROOT / "figures" / "fig_grasp_demo.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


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
    demo = _demo()
    arm = SoftArm(demo.PRESET)
    arm.reset(0)
    result = demo.scripted_grasp(arm, demo.cylinder_position(arm), lift=0.08)
    assert result["cylinder_lift_m"] > 0.05
    assert min(result["finger_positions_m"]) > SoftArm.GRIP_CLOSED + 0.005  # stopped on the cylinder
