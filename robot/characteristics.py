"""The three experiments of Schulten & Zeller's Fig. 7 on the simulated arm.

Fig. 7 (Hesselroth et al. 1994) shows, for joint 1 of the SoftArm:
(top) the slow relaxation to the final position after a pressure step,
(middle) hysteresis when pressures are stepped by a constant increment up to
an extreme and back, (bottom) the long-term drift of the position while the
total pressure is repeatedly changed by +-1 %.  Each function drives one DoF
of a :class:`cortexsim.robot.arm.SoftArm` (with the others held) and returns arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm import SoftArm
from .scene import DOF_NAMES


def _hold_command(arm: SoftArm) -> tuple[np.ndarray, np.ndarray]:
    j = arm.preset["joints"]
    mean = np.array([j[n]["mean_pressure"] for n in arm.driven_joints])
    diff = np.array([j[n]["pressure_difference"] for n in arm.driven_joints])
    return mean, diff


def _angle(arm: SoftArm, dof: str) -> float:
    return float(arm.encoder_angles()[DOF_NAMES.index(dof)])


def _send(arm: SoftArm, mean: np.ndarray, diff: np.ndarray) -> None:
    arm.command(None if arm.fixed_compliance else mean, diff)


def step_response(arm: SoftArm, dof: str, step_bar: float, duration: float,
                  before: float = 1.0, sample_period: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Joint angle after a pressure-difference step of ``step_bar`` at ``t = before``."""
    k = arm.driven_joints.index(dof)
    mean, diff = _hold_command(arm)
    _send(arm, mean, diff)
    t0, times, angles = arm.time, [], []
    while arm.time - t0 < before + duration - 1e-9:
        if arm.time - t0 >= before - 1e-9 and diff[k] == _hold_command(arm)[1][k]:
            diff = diff.copy()
            diff[k] += step_bar
            _send(arm, mean, diff)
        arm.step(sample_period)
        times.append(arm.time - t0 - before)
        angles.append(_angle(arm, dof))
    return np.array(times), np.array(angles)


@dataclass
class Sweep:
    pressure_difference: np.ndarray  # bar, commanded at each sample
    angle: np.ndarray  # rad, at the end of each dwell
    branch: np.ndarray  # 0: initial rise from 0; then 1, 2, ...: alternately down, up

    def loop_width(self) -> float:
        """Largest gap (rad) between the last down and the last up branch at equal pressure."""
        last = int(self.branch.max())
        down, up = (last - 1, last) if last % 2 == 0 else (last, last - 1)
        p_dn, q_dn = self.pressure_difference[self.branch == down], self.angle[self.branch == down]
        p_up, q_up = self.pressure_difference[self.branch == up], self.angle[self.branch == up]
        grid = np.intersect1d(np.round(p_up, 9), np.round(p_dn, 9))
        o_dn, o_up = np.argsort(p_dn), np.argsort(p_up)
        gap = np.interp(grid, p_dn[o_dn], q_dn[o_dn]) - np.interp(grid, p_up[o_up], q_up[o_up])
        return float(np.max(np.abs(gap)))


def pressure_sweep(arm: SoftArm, dof: str, amplitude: float, increment: float, dwell: float,
                   cycles: int = 2) -> Sweep:
    """Step ``dp`` of ``dof`` by ``increment`` from 0 up to +amplitude, then down and up ``cycles`` times.

    As in Fig. 7 middle: a constant increment/decrement to the two muscles
    (agonist +dp/2, antagonist -dp/2); at the extreme pressures the direction
    reverses.  The angle is read after each ``dwell`` seconds.
    """
    k = arm.driven_joints.index(dof)
    mean, diff = _hold_command(arm)
    n = int(round(amplitude / increment))
    segments = [np.arange(0, n + 1)]
    for _ in range(cycles):
        segments += [np.arange(n - 1, -n - 1, -1), np.arange(-n + 1, n + 1)]
    p_out, q_out, b_out = [], [], []
    for branch, seg in enumerate(segments):
        for step in seg:
            diff = diff.copy()
            diff[k] = step * increment
            _send(arm, mean, diff)
            arm.step(dwell)
            p_out.append(step * increment)
            q_out.append(_angle(arm, dof))
            b_out.append(branch)
    return Sweep(np.array(p_out), np.array(q_out), np.array(b_out))


def drift_run(arm: SoftArm, dof: str, duration: float, period: float, relative_change: float = 0.01,
              pressure_difference: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Alternate the total (mean) pressure of every driven DoF by ``+-relative_change``.

    ``dof`` is held at ``pressure_difference`` (at dp = 0 the angle would not
    depend on the mean pressure).  Returns ``(times, angles, phase)``: the angle at the end of each half
    period and the sign of the pressure change then.  Without drift the
    angles at equal phase stay put; with drift they wander (Fig. 7 bottom).
    """
    mean, diff = _hold_command(arm)
    diff[arm.driven_joints.index(dof)] = pressure_difference
    times, angles, phases = [], [], []
    sign = 1
    t0 = arm.time
    while arm.time - t0 < duration - 1e-9:
        if arm.fixed_compliance:
            raise ValueError("drift_run changes the mean pressure: use a variable-compliance preset")
        arm.command(mean * (1 + sign * relative_change), diff)
        arm.step(period / 2)
        times.append(arm.time - t0)
        angles.append(_angle(arm, dof))
        phases.append(sign)
        sign = -sign
    return np.array(times), np.array(angles), np.array(phases)
