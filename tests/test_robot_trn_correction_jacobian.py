"""The TRN controller's ``correction_jacobian`` / ``correction_average`` settings (issue 16, part 0).

On a linear stand-in plant (no MuJoCo) with a tiny map whose units hold distinct Jacobians,
every correction step must equal eq. [3] with the Jacobian averaged over the units an
independent numpy ranking picks: those nearest the target (the default, as published) or
those nearest the gripper's position before the step.
"""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.robot.controllers import load_settings
from cortexsim.robot.controllers.plant import Observation
from cortexsim.robot.controllers.trn import TRNController

N_UNITS = 12


class LinearPlant:
    """pixels = B theta + c + offset: an ideal arm; the offset (a drift) makes the coarse move miss."""

    def __init__(self):
        rng = np.random.default_rng(0)
        self.B = 20.0 * (rng.normal(size=(4, 3)) + 2.0 * np.eye(4, 3))
        self.c = np.array([160.0, 120.0, 160.0, 120.0])
        self.offset = np.zeros(4)

    def move(self, theta):
        theta = np.asarray(theta, np.float64)
        return theta, Observation(self.B @ theta + self.c + self.offset, theta.copy())


def settings(**ctrl):
    return load_settings({"arm": {"preset": "softarm_3dof.toml"},
                          "workspace": {"pressure_low": [-2.0] * 3, "pressure_high": [2.0] * 3},
                          "controller": {"kind": "trn", "n_units": N_UNITS, "n_steps": 10, "tolerance_px": 0.0,
                                         "lam": [5.0, 0.5], "epsilon": [0.3, 0.05], "coop_range": [4.0, 0.5],
                                         "theta_epsilon": [0.5, 0.3], "jacobian_epsilon": [0.5, 0.3],
                                         "explore": [0.3, 0.1], "n_corrections": 3, **ctrl}})


def tiny_map(plant, **ctrl):
    """12 units on the plant's image of random pressures, each with its own perturbed inverse."""
    ctl = TRNController(settings(**ctrl), 3, np.array([[100.0] * 4, [220.0] * 4]),
                        np.array([[-3.0, 3.0]] * 3), seed=0)
    rng = np.random.default_rng(5)
    thetas = rng.uniform(-1, 1, (N_UNITS, 3))
    centers = thetas @ plant.B.T + plant.c
    # distinct per-unit Jacobians, so that which units are averaged shows in every step
    jacobians = np.linalg.pinv(plant.B)[None] * rng.uniform(0.3, 1.2, (N_UNITS, 1, 1))
    jacobians += 0.002 * rng.normal(size=jacobians.shape)
    ctl.map.initialize(centers, thetas + 0.2 * rng.normal(size=thetas.shape), jacobians)
    ctl.map.t_ = 10
    # Drift the arm by the distance between two far-apart units: the coarse move to a target at
    # unit 0 lands among unit 1's neighbours, and the corrections walk back across the map.
    plant.offset = centers[1] - centers[0]
    return ctl, centers, jacobians


def target(centers):
    return centers[0] + np.array([1.0, -0.5, 0.5, 1.0])


def numpy_jacobian(centers, jacobians, x, k):
    """Mean Jacobian of the k prototypes nearest x, ranked independently of the map."""
    nearest = np.argsort(np.sum((centers - x) ** 2, axis=1))[:k]
    return jacobians[nearest].mean(axis=0), set(nearest.tolist())


@pytest.mark.parametrize("where,k", [("target", 1), ("target", 3), ("current", 1), ("current", 3)])
def test_each_correction_uses_the_jacobian_of_the_chosen_units(where, k):
    plant = LinearPlant()
    ctl, centers, jacobians = tiny_map(plant, correction_jacobian=where, correction_average=k)
    u = target(centers)
    reach = ctl.reach(plant, u)
    assert len(reach.commands) == 4          # coarse move + 3 corrections (tolerance 0, no backtrack)
    moved_units = False
    for n in range(1, 4):
        v_prev = reach.observations[n - 1].pixels
        jac, units = numpy_jacobian(centers, jacobians, v_prev if where == "current" else u, k)
        expected = reach.commands[n - 1] + jac @ (u - v_prev)          # eq. [3]
        np.testing.assert_allclose(reach.commands[n], expected, rtol=1e-9, atol=1e-9)
        moved_units |= units != numpy_jacobian(centers, jacobians, u, k)[1]
    # the check above could not tell the two settings apart if the gripper stayed among the target's units
    assert moved_units == (where == "current")


def test_default_keeps_the_published_target_jacobian_and_coarse_move():
    plant = LinearPlant()
    u = target(tiny_map(plant)[1])
    default = tiny_map(plant)[0].reach(plant, u)
    explicit = tiny_map(plant, correction_jacobian="target", correction_average=0)[0].reach(plant, u)
    current = tiny_map(plant, correction_jacobian="current")[0].reach(plant, u)
    np.testing.assert_array_equal(np.array(default.commands), np.array(explicit.commands))
    np.testing.assert_array_equal(default.commands[0], current.commands[0])   # only the corrections change
    assert not np.allclose(default.commands[1:], current.commands[1:])
    # a controller file written before the settings existed (no keys) behaves as the default
    old = tiny_map(plant)[0]
    for key in ("correction_jacobian", "correction_average"):
        del old.settings["controller"][key]
    np.testing.assert_array_equal(np.array(old.reach(plant, u).commands), np.array(default.commands))


@pytest.mark.parametrize("field,value,needle", [
    ("correction_jacobian", "winner", "target"),
    ("correction_jacobian", 3, "correction_jacobian"),
    ("correction_average", -1, ">= 0"),
    ("correction_average", N_UNITS + 1, "n_units"),
    ("n_average", N_UNITS + 1, "n_units"),
])
def test_bad_values_are_refused_naming_the_field(field, value, needle):
    with pytest.raises(ConfigError) as err:
        settings(**{field: value})
    assert f"controller.{field}" in str(err.value) and needle in str(err.value)


class LosingPlant(LinearPlant):
    """Loses the gripper (cameras see nothing) on its third movement."""

    def __init__(self):
        super().__init__()
        self.n_moves = 0

    def move(self, theta):
        self.n_moves += 1
        theta, obs = super().move(theta)
        return theta, (Observation(np.full(4, np.nan), obs.joints) if self.n_moves == 3 else obs)


@pytest.mark.parametrize("where", ["target", "current"])
def test_a_correction_that_loses_the_gripper_returns_only_with_the_current_jacobian(where):
    plant = LosingPlant()
    ctl, centers, _ = tiny_map(plant, correction_jacobian=where, backtrack=True)
    plant.n_moves = 0
    reach = ctl.reach(plant, target(centers))
    assert not reach.observations[2].visible           # the second correction lost it
    if where == "target":                              # as before the setting existed: the reach ends lost
        assert len(reach.commands) == 3 and not reach.observations[-1].visible
    else:                                              # back to the best command seen (the first correction's)
        best = int(np.nanargmin(reach.errors_px[:2]))
        assert len(reach.commands) == 4 and reach.observations[-1].visible
        np.testing.assert_array_equal(reach.commands[-1], reach.commands[best])
