"""The ten muscles of the SoftArm as a table: their coefficients and the McKibben law per bar.

Order: (dof0 agonist, dof0 antagonist, dof1 agonist, ...), as :class:`cortexsim.robot.arm.SoftArm`
orders its tendons and actuators.  A muscle's length is ``L = L_zero + l(q)``, ``l = -+ r q``
the fixed tendon's length; its tension per bar of pressure is the Chou-Hannaford law
(:mod:`cortexsim.robot.muscles`)

    exact:   F / P = A (3 cos^2 theta - 1),   cos theta = L / b   (b: thread length),
    linear:  F / P = A (c0 + c1 (L - L0))     (its tangent at the rest length L0),

``A`` the area.  The table checks once, at build time, that every muscle stays within its
range of lengths over its joint's range (so the law never leaves its domain at run time).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from cortexsim.errors import ConfigError

from .muscles import PASCAL_PER_BAR
from .scene import DOF_NAMES


@dataclass(frozen=True)
class MuscleTable:
    """Per muscle: length at q = 0 ``L_zero``, area, thread length ``b``, linear coefficients
    ``c0, c1`` about the rest length ``L0`` (all m or m^2); ``exact``: the law in use."""

    L_zero: np.ndarray
    area: np.ndarray
    b: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    L0: np.ndarray
    exact: bool

    @classmethod
    def from_preset(cls, preset: dict[str, Any], pairs: Mapping[str, Any], joint_ranges: np.ndarray
                    ) -> "MuscleTable":
        """The table of a validated preset's muscle pairs (:func:`cortexsim.robot.scene.joint_muscles`);
        ``joint_ranges``: ``(5, 2)`` limits in DOF_NAMES order.  A :class:`ConfigError` if a muscle
        would leave its length range within its joint's range, or a neutral angle lies outside it."""
        L_zero, area, b, c0, c1, L0 = [], [], [], [], [], []
        for k, name in enumerate(DOF_NAMES):
            pair = pairs[name]
            q_lo, q_hi = joint_ranges[k]
            for sign, lz in zip((-1.0, 1.0), pair.lengths_at_zero()):
                for q in (q_lo, q_hi):
                    L = lz + sign * pair.sprocket_radius * q
                    if not pair.muscle.min_length < L <= pair.muscle.thread_length + 1e-12:
                        raise ConfigError(f"joints.{name}.sprocket_radius",
                                          f"at the joint limit {q:g} rad a muscle would be {L:.4f} m long, "
                                          f"outside its range ({pair.muscle.min_length:.4f}, "
                                          f"{pair.muscle.thread_length:.4f}] m; reduce the radius or "
                                          f"move neutral_angle")
                L_zero.append(lz)
                area.append(pair.muscle.area)
                b.append(pair.muscle.thread_length)
                k0, k1 = pair.muscle.linear_coefficients()
                c0.append(k0)
                c1.append(k1)
                L0.append(pair.muscle.rest_length)
            qn = pair.neutral_angle
            if not q_lo <= qn <= q_hi:
                raise ConfigError(f"joints.{name}.neutral_angle",
                                  f"must lie in the joint range [{q_lo:g}, {q_hi:g}], got {qn:g}")
        return cls(np.array(L_zero), np.array(area), np.array(b), np.array(c0), np.array(c1), np.array(L0),
                   preset["muscle"]["law"] == "exact")

    def tension_per_bar(self, L: np.ndarray) -> np.ndarray:
        """The law's tension per bar (N/bar) at lengths ``L`` (m); negative beyond full
        contraction (the caller clips: a muscle only pulls)."""
        if self.exact:
            cos = np.minimum(L / self.b, 1.0)
            return PASCAL_PER_BAR * self.area * (3.0 * cos * cos - 1.0)
        return PASCAL_PER_BAR * self.area * (self.c0 + self.c1 * (L - self.L0))
