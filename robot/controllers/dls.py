"""Baseline with full model knowledge: inverse kinematics by damped least squares, then a joint servo.

Knows what the learned controllers do not: the target's 3-D position, the
arm's kinematics (MuJoCo's site Jacobian) and its muscles.  Inverse
kinematics on a kinematic copy of the model iterates

    dq = J^T (J J^T + lambda^2 I)^{-1} (p_target - p(q))

over the driven joints (J: the gripper site's positional Jacobian).  The joint
angles are then set through the pressures: the unloaded equilibrium of a
muscle pair, ``q - q_n = dp c0 / (2 p_mean c1 r)`` (docs/robot.md), gives the
first command, and each corrective step adds ``(2 p_mean c1 r / c0)(q* - q)``
from the encoders (an integrating joint servo, the seed's "position control
mode"), which removes gravity's and friction's offsets.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from ..scene import joint_muscles
from .base import Reach
from .plant import ArmPlant


class DLSController:
    kind = "dls"

    def __init__(self, settings: dict[str, Any]):
        self.settings = settings
        preset = settings["arm_preset"]
        pairs = joint_muscles(preset)
        driven = preset["control"]["driven"]
        gains, neutral = [], []
        for name in driven:
            c0, c1 = pairs[name].muscle.linear_coefficients()
            p_mean = preset["joints"][name]["mean_pressure"]
            gains.append(2.0 * p_mean * c1 * pairs[name].sprocket_radius / c0)
            neutral.append(pairs[name].neutral_angle)
        self.bar_per_rad = np.array(gains)
        self.neutral = np.array(neutral)

    def inverse_kinematics(self, plant: ArmPlant, target_position: np.ndarray) -> np.ndarray:
        """Driven joint angles that put the gripper site at ``target_position`` (held joints fixed)."""
        c = self.settings["controller"]
        m = plant.arm.model
        d = mujoco.MjData(m)
        d.qpos[:] = plant.arm.data.qpos
        site = m.site("gripper_site").id
        dofs = np.array([m.jnt_dofadr[m.joint(n).id] for n in plant.arm.driven_joints])
        adr = np.array([m.jnt_qposadr[m.joint(n).id] for n in plant.arm.driven_joints])
        rng_q = np.array([m.jnt_range[m.joint(n).id] for n in plant.arm.driven_joints])
        jacp = np.zeros((3, m.nv))
        lam2 = c["damping"] ** 2
        for _ in range(c["ik_iterations"]):
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            err = np.asarray(target_position) - d.site_xpos[site]
            if np.linalg.norm(err) < 1e-5:
                break
            mujoco.mj_jacSite(m, d, jacp, None, site)
            J = jacp[:, dofs]
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(3), err)
            d.qpos[adr] = np.clip(d.qpos[adr] + dq, rng_q[:, 0], rng_q[:, 1])
        return d.qpos[adr].copy()

    def reach(self, plant: ArmPlant, target_px: np.ndarray, target_position: np.ndarray | None = None,
              n_corrections: int | None = None) -> Reach:
        if target_position is None:
            raise ValueError("the model-based baseline needs the target's ground-truth position")
        c = self.settings["controller"]
        n_corr = c["n_corrections"] if n_corrections is None else n_corrections
        u = np.asarray(target_px, np.float64)
        q_star = self.inverse_kinematics(plant, target_position)
        command = (q_star - self.neutral) * self.bar_per_rad
        out = Reach()
        sent, obs = plant.move(command)
        err = out.record(sent, obs, u)
        for _ in range(n_corr):
            if err <= c["tolerance_px"]:
                break
            command = sent + self.bar_per_rad * (q_star - obs.joints)
            sent, obs = plant.move(command)
            err = out.record(sent, obs, u)
        return out

    def train_trial(self, plant: ArmPlant, target_px: np.ndarray, rng: np.random.Generator) -> Reach:
        """Nothing to learn: the baseline knows the model."""
        return Reach()

    def get_state(self) -> dict[str, np.ndarray]:
        return {"bar_per_rad": self.bar_per_rad, "neutral": self.neutral}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        self.bar_per_rad = np.asarray(state["bar_per_rad"], np.float64)
        self.neutral = np.asarray(state["neutral"], np.float64)

    @property
    def steps(self) -> int:
        return 0
