"""The TRN corrections' ``correction_update``, ``correction_box`` and ``correction_restarts`` (issue 16, part 0).

On a linear stand-in plant (no MuJoCo): a map whose Jacobian has one DoF's sign flipped (the
other branch of a fold of the arm's inverse) steers that DoF the wrong way with eq. [3] as
published, and reaches the target once the secant update corrects the Jacobian within the
movement; a target out of the command box's reach ends, with the box-constrained
corrections, at the box-constrained least-squares optimum that SciPy computes directly
from the plant, which clipping eq. [3]'s step does not find; on a plant with a fold
(|theta_2 - 1|) whose map's units near the target sit on the branch that needs a command past
the box, only a restart from a unit of the other branch reaches it.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from cortexsim.errors import ConfigError
from cortexsim.robot.controllers.plant import Observation
from cortexsim.robot.controllers.settings import command_box
from cortexsim.robot.controllers.trn import TRNController, box_constrained_step, secant_update
from test_robot_trn_correction_jacobian import settings as trn_settings

N_UNITS = 12


class ClippingPlant:
    """pixels = B theta + c + offset, commands clipped to ``box`` as :class:`ArmPlant` clips them."""

    def __init__(self, box):
        rng = np.random.default_rng(0)
        self.B = 20.0 * (rng.normal(size=(4, 3)) + 2.0 * np.eye(4, 3))
        self.c = np.array([160.0, 120.0, 160.0, 120.0])
        self.offset = np.zeros(4)
        self.box = box

    def move(self, theta):
        theta = np.clip(np.asarray(theta, np.float64), self.box[:, 0], self.box[:, 1])
        return theta, Observation(self.B @ theta + self.c + self.offset, theta.copy())


def settings(**ctrl):
    """test_robot_trn_correction_jacobian's tiny TRN preset, with 8 corrections."""
    return trn_settings(**{"n_corrections": 8, **ctrl})


def controller(flip_dof=None, **ctrl):
    """A map whose every unit holds the plant's exact inverse (one DoF's row negated: ``flip_dof``)."""
    s = settings(**ctrl)
    plant = ClippingPlant(command_box(s))
    ctl = TRNController(s, 3, np.array([[100.0] * 4, [220.0] * 4]), np.array([[-2.0, 2.0]] * 3), seed=0)
    rng = np.random.default_rng(5)
    thetas = rng.uniform(-1, 1, (N_UNITS, 3))
    inverse = np.linalg.pinv(plant.B)
    if flip_dof is not None:
        inverse[flip_dof] *= -1.0
    ctl.map.initialize(thetas @ plant.B.T + plant.c, thetas, inverse)
    ctl.map.t_ = 10
    return ctl, plant


def test_the_secant_update_maps_the_tried_displacement_and_keeps_the_rest():
    rng = np.random.default_rng(1)
    jac, dv, dth = rng.normal(size=(3, 4)), rng.normal(size=4), rng.normal(size=3)
    new = secant_update(jac, dv, dth)
    np.testing.assert_allclose(new @ dv, dth, atol=1e-12)                 # the secant condition
    ortho = rng.normal(size=4)
    ortho -= (ortho @ dv) / (dv @ dv) * dv
    np.testing.assert_allclose(new @ ortho, jac @ ortho, atol=1e-12)       # least change elsewhere
    np.testing.assert_allclose(np.linalg.matrix_rank(new - jac), 1)


@pytest.mark.parametrize("update", ["fixed", "secant"])
def test_a_jacobian_of_the_other_branch_reaches_only_with_the_secant_update(update):
    ctl, plant = controller(flip_dof=2, correction_update=update)
    plant.offset[:] = [6.0, -4.0, 5.0, 3.0]          # the coarse move misses by a few px
    rng = np.random.default_rng(2)
    coarse, final = [], []
    for theta in rng.uniform(-0.8, 0.8, (5, 3)):
        r = ctl.reach(plant, plant.B @ theta + plant.c)
        coarse.append(r.errors_px[0])
        final.append(r.final_error_px)
    if update == "secant":
        assert np.mean(final) < 0.05 * np.mean(coarse), (coarse, final)
    else:   # the flipped DoF's error doubles every step until the box stops it
        assert np.mean(final) > np.mean(coarse), (coarse, final)


@pytest.mark.parametrize("boxed", [False, True])
def test_an_unreachable_target_ends_at_the_box_constrained_optimum_only_with_the_box(boxed):
    ctl, plant = controller(correction_box=boxed, n_corrections=3)
    box = plant.box
    want = np.array([0.5, -1.0, box[2, 1] + 1.5])     # its exact command is 1.5 bar beyond the wrist's limit
    u = plant.B @ want + plant.c
    optimum = lsq_linear(plant.B, u - plant.c, bounds=(box[:, 0], box[:, 1])).x   # independent: SciPy on B
    r = ctl.reach(plant, u)
    final = r.commands[-1]
    best = float(np.linalg.norm(plant.B @ optimum + plant.c - u))
    reached = float(np.linalg.norm(plant.B @ final + plant.c - u))
    if boxed:
        np.testing.assert_allclose(final, optimum, atol=1e-6)
    else:   # eq. [3] clipped: the wrist sits at its limit, the others where the unclipped step put them
        assert final[2] == pytest.approx(box[2, 1]) and reached > best + 1.0, (reached, best)


def test_the_box_step_is_eq3_inside_the_box_and_feasible_outside():
    rng = np.random.default_rng(3)
    jac = rng.normal(size=(3, 4))
    box = np.array([[-1.0, 1.0]] * 3)
    theta, small = np.zeros(3), 0.01 * rng.normal(size=4)
    np.testing.assert_array_equal(box_constrained_step(jac, small, theta, box), jac @ small)
    big = 100.0 * rng.normal(size=4)
    step = box_constrained_step(jac, big, theta, box, gain=0.5)
    assert np.all(theta + 0.5 * step >= box[:, 0] - 1e-9) and np.all(theta + 0.5 * step <= box[:, 1] + 1e-9)


def test_defaults_keep_the_published_corrections():
    u = None
    runs = {}
    for name, ctrl in {"default": {}, "explicit": {"correction_update": "fixed", "correction_box": False,
                                                      "correction_restarts": 0}}.items():
        ctl, plant = controller(flip_dof=1, **ctrl)
        plant.offset[:] = [6.0, -4.0, 5.0, 3.0]
        u = plant.B @ np.array([0.3, -0.2, 0.4]) + plant.c if u is None else u
        runs[name] = np.array(ctl.reach(plant, u).commands)
    ctl, plant = controller(flip_dof=1)
    plant.offset[:] = [6.0, -4.0, 5.0, 3.0]
    for key in ("correction_update", "correction_box", "correction_restarts"):   # a file saved before them
        del ctl.settings["controller"][key]
    np.testing.assert_array_equal(runs["default"], runs["explicit"])
    np.testing.assert_array_equal(np.array(ctl.reach(plant, u).commands), runs["default"])


@pytest.mark.parametrize("field,value,needle", [
    ("correction_update", "broyden", "secant"),
    ("correction_box", "yes", "correction_box"),
    ("correction_restarts", 11, "[0, 10]"),
])
def test_bad_values_are_refused_naming_the_field(field, value, needle):
    with pytest.raises(ConfigError) as err:
        settings(**{field: value})
    assert f"controller.{field}" in str(err.value) and needle in str(err.value)


class FoldPlant(ClippingPlant):
    """pixels = B (theta_0, theta_1, |theta_2 - FOLD|) + c: two branches of theta_2 meet at FOLD."""

    FOLD = 1.0

    def move(self, theta):
        theta = np.clip(np.asarray(theta, np.float64), self.box[:, 0], self.box[:, 1])
        q = np.array([theta[0], theta[1], abs(theta[2] - self.FOLD)])
        return theta, Observation(self.B @ q + self.c, theta.copy())


@pytest.mark.parametrize("restarts", [0, 2])
def test_a_target_beyond_the_box_on_the_maps_branch_is_reached_by_a_restart_on_the_other(restarts):
    s = settings(correction_restarts=restarts, backtrack=True, n_corrections=6)
    plant = FoldPlant(command_box(s))
    # the target: |theta_2 - 1| = 2.5, i.e. theta_2 = 3.5 (beyond the box's 3) or -1.5 (inside)
    want = np.array([0.3, -0.2, -1.5])
    u = plant.move(want)[1].pixels
    rng = np.random.default_rng(7)
    upper = np.array([0.3, -0.2, 2.9]) + 0.05 * rng.normal(size=(4, 3))      # the map's branch, at the box
    lower = want + np.array([[0.6, 0.5, -0.4], [-0.5, 0.6, 0.4]])              # two units of the other one
    far = rng.uniform(-2.5, -2.0, (N_UNITS - 6, 3))
    thetas = np.vstack([upper, lower, far])
    centers = np.array([plant.move(t)[1].pixels for t in thetas])
    inverse = np.linalg.pinv(plant.B)
    jacobians = np.array([inverse if t[2] > FoldPlant.FOLD else np.diag([1.0, 1.0, -1.0]) @ inverse
                          for t in thetas])
    ctl = TRNController(s, 3, np.array([[100.0] * 4, [220.0] * 4]), np.array([[-2.0, 2.0]] * 3), seed=0)
    ctl.map.initialize(centers, thetas, jacobians)
    ctl.map.t_ = 10
    nearest = np.argsort(np.sum((centers - u) ** 2, axis=1))
    assert set(nearest[:4].tolist()) == {0, 1, 2, 3}          # the target's own units: the wrong branch
    r = ctl.reach(plant, u)
    if restarts:
        assert r.final_error_px < 0.05, r.errors_px
        assert r.commands[-1][2] < FoldPlant.FOLD              # ended on the other branch
    else:
        assert r.final_error_px > 5.0 and r.commands[-1][2] > FoldPlant.FOLD, r.errors_px
