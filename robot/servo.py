"""The integrating joint servo on the encoders: joint set-points in, pressure differences out.

A muscle pair at rest without load sits where its two tensions balance; linearising the
McKibben law about the neutral angle ``q_n`` gives (docs/robot.md)

    q - q_n = dp c0 / (2 p_mean c1 r),

``c0, c1`` the law's linear coefficients, ``r`` the sprocket radius, ``p_mean`` the mean
pressure.  Its inverse slope ``k = 2 p_mean c1 r / c0`` (bar per rad) turns an angle into a
pressure difference: the first command for a set-point ``q*`` is ``dp = k (q* - q_n)``, each
correction adds ``k (q* - q)`` from the encoders.  The correction integrates the error, so
it removes the offsets the unloaded model does not know (gravity's load, dry friction):
Schulten & Zeller's "position control mode".  :class:`ServoLaw` is the law, shared by the
model-based reaching baseline (:mod:`cortexsim.robot.controllers.dls`) and the grasps
(:class:`JointServo`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from cortexsim.errors import ConfigError

from .arm import SoftArm
from .scene import DOF_NAMES, joint_muscles


@dataclass(frozen=True)
class ServoLaw:
    """Per DoF: gain ``k`` (bar/rad), neutral angle ``q_n`` (rad) and mean pressure (bar)."""

    gain: np.ndarray
    neutral: np.ndarray
    mean: np.ndarray

    @classmethod
    def from_preset(cls, preset: dict[str, Any], dofs: Sequence[str]) -> "ServoLaw":
        """``k = 2 p_mean c1 r / c0`` for each of ``dofs`` from a validated SoftArm preset."""
        pairs = joint_muscles(preset)
        k, qn, mean = [], [], []
        for n in dofs:
            c0, c1 = pairs[n].muscle.linear_coefficients()
            p = preset["joints"][n]["mean_pressure"]
            k.append(2.0 * p * c1 * pairs[n].sprocket_radius / c0)
            qn.append(pairs[n].neutral_angle)
            mean.append(p)
        return cls(np.array(k), np.array(qn), np.array(mean))

    def first_command(self, q_star: np.ndarray) -> np.ndarray:
        """The open-loop pressure differences ``k (q* - q_n)`` for set-points ``q*``."""
        return (q_star - self.neutral) * self.gain

    def correct(self, last: np.ndarray, q_star: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The next command ``last + k (q* - q)`` from the encoder angles ``q``."""
        return last + self.gain * (q_star - q)


class JointServo:
    """The servo of all five DoFs of one arm (the grasps): set-points in, pressures sent.

    It starts each move from its last command (the pressures actually sent, after the
    valves' clipping), so that it keeps what it learned about gravity's load: use one
    servo per arm for successive moves.
    """

    def __init__(self, arm: SoftArm):
        if arm.driven_joints != DOF_NAMES:
            raise ConfigError("control.driven", "the grasp needs all five DoF driven (scenes/softarm_grasp.toml)")
        self.arm = arm
        self.law = ServoLaw.from_preset(arm.preset, DOF_NAMES)
        self.dp: np.ndarray | None = None

    @property
    def gain(self) -> np.ndarray:
        """``k`` per DoF (bar/rad)."""
        return self.law.gain

    @property
    def neutral(self) -> np.ndarray:
        """Neutral angle per DoF (rad)."""
        return self.law.neutral

    @property
    def mean(self) -> np.ndarray:
        """Mean pressure per DoF (bar), sent with every command."""
        return self.law.mean

    def move(self, q_star: np.ndarray, n: int = 10, settle: float = 3.0, tolerance: float = 1e-3) -> np.ndarray:
        """Servo all five joints to ``q_star``: ``n`` commands, each followed by
        ``arm.settle(settle, tolerance)``; returns the final encoder angles."""
        arm, law = self.arm, self.law
        q_star = np.asarray(q_star, np.float64)
        dp = law.first_command(q_star) if self.dp is None else law.correct(self.dp, q_star, arm.encoder_angles())
        for _ in range(n):
            sent = arm.command(self.mean, dp)
            arm.settle(settle, tolerance)
            self.dp = sent[:, 0] - sent[:, 1]
            dp = law.correct(self.dp, q_star, arm.encoder_angles())
        return arm.encoder_angles()

    def move_along(self, q_from: np.ndarray, q_to: np.ndarray, n_sub: int = 6, n_each: int = 2,
                   n_final: int = 10) -> np.ndarray:
        """Servo through ``n_sub`` set-points interpolated from ``q_from`` to ``q_to`` (joint space).

        The light distal joints answer faster than the heavy shoulder: after one jump the
        fingers would sweep sideways while the shoulder still travels.  Small steps keep
        the motion near the straight joint-space path (for the hand-down poses within 1 mm
        of vertical).
        """
        q_from, q_to = np.asarray(q_from, np.float64), np.asarray(q_to, np.float64)
        for s in np.linspace(0.0, 1.0, n_sub + 1)[1:-1]:
            self.move(q_from + s * (q_to - q_from), n=n_each, settle=1.5)
        return self.move(q_to, n=n_final)
