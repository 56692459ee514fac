"""McKibben pneumatic muscle ("rubbertuator") force law.

A McKibben muscle is a rubber tube inside a braided sleeve of inextensible
threads.  Each thread has length ``b`` and winds ``n`` times around the tube;
the braid angle ``theta`` (between thread and tube axis) fixes the muscle
length ``L = b cos(theta)``.  Chou & Hannaford (1996, IEEE Trans. Robot.
Autom. 12(1), eq. 4) derive from virtual work

    F(P, L) = (pi D0^2 P / 4) (3 cos^2(theta) - 1),   cos(theta) = L / b,

with ``D0 = b / (n pi)`` the tube diameter the braid would have at
``theta = 90 deg``.  (Tondu & Lopez 2000 write the same law as
``F = pi r0^2 P [a (1 - eps)^2 - b]`` in terms of the contraction ratio eps.)
The force is linear in the gauge pressure ``P`` and falls with contraction,
vanishing at ``cos^2(theta) = 1/3`` (theta = 54.7 deg), the maximal
contraction.  A muscle can only pull: where the law would go negative the
tension is zero.

Here each muscle is parameterised by ``D0``, its length ``L0`` at the joint's
neutral angle and its braid angle ``theta0`` there; then
``b = L0 / cos(theta0)``.

The *linearised* law is the tangent at ``L0``:

    F_lin(P, L) = (pi D0^2 P / 4) [c0 + c1 (L - L0)],
    c0 = 3 cos^2(theta0) - 1,   c1 = 6 L0 / b^2 = 6 cos^2(theta0) / L0,

which MuJoCo's affine actuator gain represents exactly; the exact law is
obtained by re-linearising at the current length every physics step
(see :mod:`cortexsim.robot.arm`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PASCAL_PER_BAR = 1.0e5


@dataclass(frozen=True)
class McKibbenMuscle:
    """Geometry of one McKibben muscle.

    Parameters
    ----------
    diameter:
        ``D0`` in metres (diameter at a 90 deg braid angle).
    rest_length:
        ``L0`` in metres, the length at the joint's neutral angle.
    rest_braid_angle:
        ``theta0`` in radians at ``L0``; must lie in (0, 54.7 deg).
    """

    diameter: float
    rest_length: float
    rest_braid_angle: float

    @property
    def thread_length(self) -> float:
        """``b = L0 / cos(theta0)``: the longest the muscle can ever be."""
        return self.rest_length / np.cos(self.rest_braid_angle)

    @property
    def area(self) -> float:
        """``pi D0^2 / 4`` in m^2."""
        return np.pi * self.diameter**2 / 4.0

    @property
    def min_length(self) -> float:
        """Length of zero force, ``b / sqrt(3)`` (maximal contraction)."""
        return self.thread_length / np.sqrt(3.0)

    def linear_coefficients(self) -> tuple[float, float]:
        """``(c0, c1)`` of the tangent law ``F/(A P) = c0 + c1 (L - L0)``."""
        cos2 = np.cos(self.rest_braid_angle) ** 2
        return 3.0 * cos2 - 1.0, 6.0 * cos2 / self.rest_length


def mckibben_force(muscle: McKibbenMuscle, pressure_bar: np.ndarray | float,
                   length: np.ndarray | float) -> np.ndarray:
    """Exact Chou-Hannaford tension in newtons (>= 0).

    ``F = (pi D0^2 P / 4)(3 (L/b)^2 - 1)``, clipped at 0 (a muscle cannot
    push) and with ``L`` clipped at ``b`` (the braid is inextensible).
    """
    b = muscle.thread_length
    cos_theta = np.minimum(np.asarray(length, dtype=float) / b, 1.0)
    per_pascal = muscle.area * (3.0 * cos_theta**2 - 1.0)
    force = np.asarray(pressure_bar, dtype=float) * PASCAL_PER_BAR * per_pascal
    return np.maximum(force, 0.0)


def mckibben_force_linear(muscle: McKibbenMuscle, pressure_bar: np.ndarray | float,
                          length: np.ndarray | float) -> np.ndarray:
    """Tangent-linearised law ``F = A P [c0 + c1 (L - L0)]``, clipped at 0."""
    c0, c1 = muscle.linear_coefficients()
    per_pascal = muscle.area * (c0 + c1 * (np.asarray(length, dtype=float) - muscle.rest_length))
    force = np.asarray(pressure_bar, dtype=float) * PASCAL_PER_BAR * per_pascal
    return np.maximum(force, 0.0)


def pair_stiffness(muscle: McKibbenMuscle, sprocket_radius: float, mean_pressure_bar: float) -> float:
    """Joint stiffness of an agonist-antagonist pair at the neutral angle.

    With ``L_ag = L0 - r (q - qn)`` and ``L_ant = L0 + r (q - qn)`` the joint
    torque is ``tau = r (F_ag - F_ant)``; differentiating the linear law gives

        K = -d tau / d q = 2 r^2 A c1 p_mean,

    so stiffness grows in proportion to the mean pressure (Fig. 6 caption:
    "the sum of the pressures modulates the joint stiffness").
    """
    _, c1 = muscle.linear_coefficients()
    return 2.0 * sprocket_radius**2 * muscle.area * c1 * mean_pressure_bar * PASCAL_PER_BAR


def pair_equilibrium_offset(muscle: McKibbenMuscle, sprocket_radius: float,
                            mean_pressure_bar: float, pressure_difference_bar: float) -> float:
    """Unloaded equilibrium ``q - qn = dp c0 / (2 p_mean c1 r)`` of the linear law."""
    c0, c1 = muscle.linear_coefficients()
    return pressure_difference_bar * c0 / (2.0 * mean_pressure_bar * c1 * sprocket_radius)
