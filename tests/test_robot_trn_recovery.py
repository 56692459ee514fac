"""How a TRN reach with ``correction_probes`` recovers (issue 16, part 0): from a gripper lost out of
view, and from a measured Jacobian that stopped describing the arm.

Linear stand-in plants (no MuJoCo), built on test_robot_trn_secant_box's: one sees the gripper only
inside a window of the image (a step that overshoots loses it, as a poorly trained unit's Jacobian
throws the SoftArm's marker out of a camera); one negates a column of its forward Jacobian in the
middle of a reach (the linearization the probes measured is then wrong, as near a fold or inside the
hysteresis band).
"""

from __future__ import annotations

import numpy as np
import pytest

import cortexsim.robot.controllers.trn as trn
from cortexsim.robot.controllers.plant import Observation
from test_robot_trn_secant_box import ClippingPlant, controller

PROBE_BAR = 0.25
OFFSET = [6.0, -4.0, 5.0, 3.0]           # the coarse move misses by a few px
WANT = np.array([0.3, -0.4, 0.5])        # the target's command


class NarrowViewPlant(ClippingPlant):
    """The gripper is seen only within ``HALF`` px of the image centre ``c`` in every coordinate."""

    HALF = 40.0

    def move(self, theta):
        theta, obs = super().move(theta)
        seen = bool(np.all(np.abs(obs.pixels - self.c) <= self.HALF))
        return theta, Observation(obs.pixels if seen else np.full(4, np.nan), obs.joints)


class SwitchingPlant(ClippingPlant):
    """From its ``at``-th move on, column ``dof`` of B is negated (the arm is not what was measured)."""

    def __init__(self, box, at: int, dof: int):
        super().__init__(box)
        self.moves, self.at, self.dof = 0, at, dof

    def move(self, theta):
        self.moves += 1
        if self.moves == self.at:
            self.B = self.B.copy()
            self.B[:, self.dof] *= -1.0
        return super().move(theta)


def probe_blocks(commands: list[np.ndarray]) -> list[int]:
    """Indices i of the commands from which three moves in a row each change one DoF, in turn, by PROBE_BAR."""
    d = np.diff(np.array(commands), axis=0)
    return [i for i in range(len(d) - 2)
            if all(np.count_nonzero(np.abs(d[i + j]) > 1e-12) == 1 and abs(d[i + j][j]) == pytest.approx(PROBE_BAR)
                   for j in range(3))]


def test_a_gripper_lost_by_a_correction_is_brought_back_and_the_reach_ends_on_target():
    def reach(probes):
        ctl, plant = controller(correction_probes=probes, backtrack=True, tolerance_px=0.3, probe_bar=PROBE_BAR)
        plant = NarrowViewPlant(plant.box)
        plant.offset[:] = OFFSET
        ctl.map.jacobian_[:] *= 8.0          # every correction overshoots sevenfold
        return ctl.reach(plant, plant.B @ WANT + plant.c)

    lost = reach(0)
    assert np.isfinite(lost.errors_px[0]) and np.isnan(lost.errors_px[1])   # the first correction lost it
    assert np.isnan(lost.final_error_px)                                      # and the reach ended unseen
    back = reach(1)
    assert np.isnan(back.errors_px[1])
    np.testing.assert_array_equal(back.commands[2], back.commands[0])        # back to the best command seen
    assert back.final_error_px <= 0.3, back.errors_px


@pytest.mark.parametrize("dof", [0, 1, 2])
def test_a_measured_series_stops_once_the_error_keeps_rising_and_the_arm_is_measured_again(dof, monkeypatch):
    def reach(switch_at):
        ctl, plant = controller(flip_dof=2, correction_probes=2, backtrack=True, tolerance_px=0.3,
                                probe_bar=PROBE_BAR)
        if switch_at is not None:
            plant = SwitchingPlant(plant.box, switch_at, dof)
        plant.offset[:] = OFFSET
        return ctl.reach(plant, plant.B @ WANT + plant.c)

    steady = reach(None)
    first = probe_blocks(steady.commands)
    assert len(first) == 1 and steady.final_error_px <= 0.3
    # the arm changes at the measured series' second step: the probes' F is then wrong in one column
    changed = reach(first[0] + 5)
    blocks = probe_blocks(changed.commands)
    assert len(blocks) == 2 and changed.final_error_px <= 0.3, changed.errors_px
    # the second probes start from the best command seen (the series drifted off it)
    best = int(np.nanargmin(changed.errors_px[:blocks[1]]))
    np.testing.assert_array_equal(changed.commands[blocks[1]], changed.commands[best])
    series = changed.errors_px[blocks[0] + 3: blocks[1]]          # the first measured series' errors
    rises = np.diff(series) > 0
    assert rises[-trn.MEASURED_MAX_RISES:].all() and len(series) - 1 < 8   # stopped by the rises, not n_corrections
    # each rise halved the trust region: after k rises no DoF moves more than PROBE_TRUST_BAR / 2^k
    steps = np.abs(np.diff(np.array(changed.commands[blocks[0] + 3: blocks[1]]), axis=0)).max(axis=1)
    before = np.concatenate([[0], np.cumsum(rises)[:-1]])
    assert np.all(steps <= trn.PROBE_TRUST_BAR * 0.5 ** before + 1e-12)
    assert before[-1] >= 1                        # (the property is tested on a step after a rise)

    # without the stop the wrong linearization is followed to the end of the series
    monkeypatch.setattr(trn, "MEASURED_MAX_RISES", 100)
    blind = reach(first[0] + 5)
    blind_blocks = probe_blocks(blind.commands)
    assert blind_blocks[1] - 1 - (blind_blocks[0] + 3) == 8    # all 8 corrections, then the return to the best
