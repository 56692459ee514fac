"""The simulated SoftArm robot world (Schulten & Zeller, section "Visuo-Motor Control in Robotics").

``cortexsim.robot.arm.SoftArm`` is the arm (pressures in, encoder angles and camera
pixels out), ``cortexsim.robot.vision`` the colour-blob gripper detector of Schulten &
Zeller's Fig. 9, ``cortexsim.robot.env`` its Gymnasium environments: importing this package
registers ``cortexsim/SoftArmReach-v0`` (:class:`cortexsim.robot.env.SoftArmReachEnv`) and
``cortexsim/SoftArmGrasp-v0`` (:class:`cortexsim.robot.grasp_env.SoftArmGraspEnv`).
"""

from __future__ import annotations

if __name__ == "robot":  # imported from the checkout by its folder name
    raise ImportError(
        "the SoftArm package installs as `cortexsim.robot` (a top-level `robot` collides with "
        "Robot Framework's package): write `from cortexsim.robot import SoftArm`")

from . import gl as _gl

# MuJoCo reads MUJOCO_GL when it is first imported: choose it before anything
# below imports mujoco (the probe runs in a subprocess, ~0.5 s, once).
_gl.configure()

from .arm import CommandError, SettleResult, SoftArm  # noqa: E402
from .registration import register as register_environments  # noqa: E402

register_environments()

__all__ = ["SoftArm", "SettleResult", "CommandError"]
