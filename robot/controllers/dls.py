"""Baseline with full model knowledge: inverse kinematics by damped least squares, then a joint servo.

Knows what the learned controllers do not: the target's 3-D position, the arm's kinematics
(MuJoCo's site Jacobian) and its muscles.  Inverse kinematics on a kinematic copy of the
model (:meth:`cortexsim.robot.kinematics.ArmKinematics.reach_site`) iterates

    dq = J^T (J J^T + lambda^2 I)^{-1} (p_target - p(q))

over the driven joints (J: the gripper site's positional Jacobian; ``damping`` = lambda and
``ik_iterations`` from the preset).  The joint angles are then set through the pressures
by the integrating joint servo (:class:`cortexsim.robot.servo.ServoLaw`, Schulten &
Zeller's "position control mode"): the unloaded equilibrium of each muscle pair,
``q - q_n = dp c0 / (2 p_mean c1 r)`` (docs/robot.md), gives the first command, and each
corrective step adds ``(2 p_mean c1 r / c0)(q* - q)`` from the encoders, which removes
gravity's and friction's offsets.  It stops when the cameras see the gripper within
``tolerance_px`` of the target or after ``n_corrections`` corrections.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cortexsim.errors import CortexsimError

from ..arm import SoftArm
from ..kinematics import ArmKinematics
from ..servo import ServoLaw
from .base import Policy, Reach, ReachSteps, run_reach
from .plant import ArmPlant, Observation


class DLSController(Policy):
    """The model-based reaching baseline: IK on the true target position, then the joint servo."""

    kind = "dls"

    def __init__(self, settings: dict[str, Any]):
        self.settings = settings
        preset = settings["arm_preset"]
        self.servo = ServoLaw.from_preset(preset, preset["control"]["driven"])
        self._kinematic_arm: SoftArm | None = None   # a model copy for act()'s inverse kinematics

    @property
    def bar_per_rad(self) -> np.ndarray:
        """The servo's gain ``k = 2 p_mean c1 r / c0`` per driven DoF (bar/rad)."""
        return self.servo.gain

    @property
    def neutral(self) -> np.ndarray:
        """The driven DoFs' neutral angles (rad)."""
        return self.servo.neutral

    def inverse_kinematics(self, plant: ArmPlant, target_position: np.ndarray) -> np.ndarray:
        """Driven joint angles that put the gripper site at ``target_position`` (held joints fixed)."""
        return self.solve_ik(plant.arm, target_position)

    def solve_ik(self, arm: SoftArm, target_position: np.ndarray) -> np.ndarray:
        """:meth:`inverse_kinematics` from ``arm``'s current pose (a kinematic copy of it)."""
        c = self.settings["controller"]
        kin = ArmKinematics(arm, arm.driven_joints)
        return kin.reach_site(target_position, c["damping"], c["ik_iterations"])

    def reach(self, plant: ArmPlant, target_px: np.ndarray, target_position: np.ndarray | None = None,
              n_corrections: int | None = None) -> Reach:
        """Move the gripper to ``target_position`` (ground truth, required), judged by the cameras
        at ``target_px``; ``n_corrections`` overrides the preset's."""
        if target_position is None:
            raise ValueError("the model-based baseline needs the target's ground-truth position")
        q_star = self.inverse_kinematics(plant, target_position)
        return run_reach(self.reach_steps(target_px, q_star, n_corrections), plant.move)

    def policy_steps(self, target_px: np.ndarray, start: Observation, info: Mapping[str, Any]) -> ReachSteps:
        """The reach loop for :meth:`act`, from the ground truth in the environment's ``info``.

        The side channel: ``act(observation, info)`` with the reach environment's ``info``,
        whose ``target_position`` (m) is the target and ``qpos`` (the MuJoCo model's joint
        positions) the pose the inverse kinematics starts from, as :meth:`reach` starts from
        its plant's arm.  ``policy_options``: ``n_corrections``.
        """
        if "target_position" not in info or "qpos" not in info:
            raise CortexsimError("the model-based baseline needs ground truth: call act(observation, info) "
                                 "with the reach environment's info (its target_position and qpos)")
        if self._kinematic_arm is None:
            self._kinematic_arm = SoftArm(self.settings["arm_preset"])
        self._kinematic_arm.data.qpos[:] = np.asarray(info["qpos"], np.float64)
        q_star = self.solve_ik(self._kinematic_arm, np.asarray(info["target_position"], np.float64))
        return self.reach_steps(target_px, q_star, **self.policy_options)

    def reach_steps(self, target_px: np.ndarray, q_star: np.ndarray, n_corrections: int | None = None) -> ReachSteps:
        """:meth:`reach` as a generator of commands, to the joint angles ``q_star`` (from the IK)."""
        c = self.settings["controller"]
        n_corr = c["n_corrections"] if n_corrections is None else n_corrections
        u = np.asarray(target_px, np.float64)
        command = self.servo.first_command(q_star)
        out = Reach()
        sent, obs = yield command
        err = out.record(sent, obs, u)
        for _ in range(n_corr):
            if err <= c["tolerance_px"]:
                break
            command = self.servo.correct(sent, q_star, obs.joints)
            sent, obs = yield command
            err = out.record(sent, obs, u)
        return out

    def train_trial(self, plant: ArmPlant, target_px: np.ndarray, rng: np.random.Generator) -> Reach:
        """Nothing to learn: the baseline knows the model."""
        return Reach()

    def get_state(self) -> dict[str, np.ndarray]:
        """The servo's gains and neutral angles."""
        return {"bar_per_rad": self.bar_per_rad, "neutral": self.neutral}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Load the gains and neutral angles of :meth:`get_state`."""
        self.servo = ServoLaw(np.asarray(state["bar_per_rad"], np.float64), np.asarray(state["neutral"], np.float64),
                              self.servo.mean)

    @property
    def steps(self) -> int:
        """Learning steps taken: none."""
        return 0
