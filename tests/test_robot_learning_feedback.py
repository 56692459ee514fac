"""The TRN controller's feedback loop and continued learning on a linear stand-in plant (no MuJoCo)."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.robot.controllers import load_settings
from cortexsim.robot.controllers.plant import Observation
from cortexsim.robot.controllers.trn import TRNController


class LinearPlant:
    """pixels = B theta + c (+ offset): an ideal arm whose inverse is known."""

    def __init__(self, seed=0):
        rng = np.random.default_rng(seed)
        self.B = 20.0 * (rng.normal(size=(4, 3)) + 2.0 * np.eye(4, 3))
        self.c = np.array([160.0, 120.0, 160.0, 120.0])
        self.offset = np.zeros(4)
        self.n_moves = 0

    def move(self, theta):
        theta = np.asarray(theta, np.float64)
        self.n_moves += 1
        return theta, Observation(self.B @ theta + self.c + self.offset, theta.copy())


def controller(plant, jacobian_scale=1.0, **ctrl):
    s = load_settings({"arm": {"preset": "softarm_3dof.toml"},
                       "workspace": {"pressure_low": [-2.0] * 3, "pressure_high": [2.0] * 3},
                       "controller": {"kind": "trn", "n_units": 12, "n_steps": 10, "tolerance_px": 0.0,
                                      "lam": [5.0, 0.5], "epsilon": [0.3, 0.05], "coop_range": [4.0, 0.5],
                                      "theta_epsilon": [0.5, 0.3], "jacobian_epsilon": [0.5, 0.3],
                                      "explore": [0.3, 0.1],
                                      "n_corrections": 8, **ctrl}})
    box = np.array([[-3.0, 3.0]] * 3)
    ctl = TRNController(s, 3, np.array([[100.0] * 4, [220.0] * 4]), box, seed=0)
    pinv = np.linalg.pinv(plant.B)
    rng = np.random.default_rng(5)
    thetas = rng.uniform(-1, 1, (12, 3))
    centers = thetas @ plant.B.T + plant.c
    ctl.map.initialize(centers, thetas, jacobian_scale * pinv)
    ctl.map.t_ = 10   # past the schedules: final rates
    return ctl


def targets(plant, n, seed=1):
    rng = np.random.default_rng(seed)
    return [plant.B @ t + plant.c for t in rng.uniform(-0.8, 0.8, (n, 3))]


@pytest.mark.parametrize("backtrack", [False, True])
def test_an_overshooting_jacobian_diverges_unless_the_gain_adapts(backtrack):
    plant = LinearPlant()
    ctl = controller(plant, jacobian_scale=3.0, backtrack=backtrack)
    plant.offset[:] = [6.0, -4.0, 5.0, 3.0]    # the map's coarse move misses by a few px
    coarse, final = [], []
    for u in targets(plant, 5):
        r = ctl.reach(plant, u)
        coarse.append(r.errors_px[0])
        final.append(r.final_error_px)
    if backtrack:
        assert np.mean(final) < 0.1 * np.mean(coarse), (coarse, final)
    else:
        assert np.mean(final) > np.mean(coarse), (coarse, final)


def test_an_underestimating_jacobian_converges_faster_with_an_adaptive_gain():
    finals = {}
    for backtrack in (False, True):
        plant = LinearPlant()
        ctl = controller(plant, jacobian_scale=0.2, backtrack=backtrack, n_corrections=6)
        plant.offset[:] = [6.0, -4.0, 5.0, 3.0]
        finals[backtrack] = np.mean([ctl.reach(plant, u).final_error_px for u in targets(plant, 5)])
    assert finals[True] < 0.5 * finals[False], finals


def test_a_reach_that_ends_worse_than_its_best_returns_to_the_best_command():
    plant = LinearPlant()
    ctl = controller(plant, jacobian_scale=-1.0, backtrack=True, n_corrections=3)  # wrong sign
    plant.offset[:] = [6.0, -4.0, 5.0, 3.0]
    r = ctl.reach(plant, targets(plant, 1)[0])
    assert r.final_error_px == pytest.approx(min(r.errors_px[:-1]))
    np.testing.assert_array_equal(r.commands[-1], r.commands[int(np.argmin(r.errors_px[:-1]))])


def _drifting_errors(shared, learn, n=40):
    plant = LinearPlant()
    ctl = controller(plant, backtrack=True, shared_correction=shared, continued_rate_floor=0.0,
                     continued_coop_range=0.5, n_corrections=4)
    plant.offset[:] = [15.0, -10.0, 12.0, 8.0]   # a drift that moved the whole map alike
    coarse = [ctl.reach(plant, u, learn=learn).errors_px[0] for u in targets(plant, n, seed=3)]
    return np.array(coarse), ctl


def test_a_shared_offset_follows_a_drift_of_the_whole_map():
    frozen, _ = _drifting_errors(0.0, learn=False)
    shared, ctl = _drifting_errors(0.3, learn=True)
    assert np.mean(shared[-10:]) < 0.3 * np.mean(frozen[-10:]), (frozen[-10:], shared[-10:])
    assert np.abs(ctl.bias).max() > 0
    # and it is part of the saved state
    clone = controller(LinearPlant())
    clone.set_state(ctl.get_state())
    np.testing.assert_array_equal(clone.bias, ctl.bias)
    state = ctl.get_state()
    state.pop("bias")                      # a file from before the shared offset
    clone.set_state(state)
    assert not clone.bias.any()
