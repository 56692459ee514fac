"""The simulated SoftArm robot world (seed section "Visuo-Motor Control in Robotics").

``robot.arm.SoftArm`` is the arm (pressures in, encoder angles and camera
pixels out), ``robot.env.SoftArmEnv`` a Gymnasium-shaped wrapper,
``robot.vision`` the colour-blob gripper detector of the seed's Fig. 9.
"""

from __future__ import annotations

from . import gl as _gl

# MuJoCo reads MUJOCO_GL when it is first imported: choose it before anything
# below imports mujoco (the probe runs in a subprocess, ~0.5 s, once).
_gl.configure()

from .arm import CommandError, SettleResult, SoftArm  # noqa: E402

__all__ = ["SoftArm", "SettleResult", "CommandError"]
