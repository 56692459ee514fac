"""TRN + Jacobian controller on a small SoftArm task (tiny budgets; the full curve is fig11)."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.robot.controllers import build_controller, load_settings, make_plant, make_targets
from cortexsim.robot.controllers.evaluation import evaluate_controller
from cortexsim.robot.controllers.store import load_controller, save_controller
from cortexsim.robot.controllers.training import trial_rngs

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_learning_trn')


def small_trn(**controller) -> dict:
    """A small arm task: a narrower pressure box, 30 units, schedules over 40 steps."""
    return load_settings({
        "arm": {"preset": "softarm_3dof.toml"},
        "workspace": {"pressure_low": [-1.5, -1.5, -1.5], "pressure_high": [1.5, 1.5, 1.5],
                      "settle_time": 2.0},
        "controller": {"kind": "trn", "n_units": 30, "n_steps": 40, "lam": [5.0, 0.5],
                       "epsilon": [0.3, 0.05], "coop_range": [8.0, 0.5], "theta_epsilon": [0.7, 0.3],
                       "jacobian_epsilon": [0.7, 0.3], "explore": [0.4, 0.15], "n_corrections": 3,
                       **controller},
    })


@pytest.fixture(scope="module")
def trained():
    settings = small_trn()
    plant, gen = make_plant(settings, 1), make_targets(settings)
    ctl = build_controller(settings, 0, plant, gen)
    held_out = gen.sample(6, seed=999)
    eval_plant = make_plant(settings, 2)
    before = evaluate_controller(ctl, eval_plant, held_out)
    for k in range(40):
        target_rng, explore_rng = trial_rngs(0, k)
        ctl.train_trial(plant, gen.draw(target_rng)[0], explore_rng)
    after = evaluate_controller(ctl, eval_plant, held_out)
    yield settings, ctl, before, after, plant
    for p in (plant, gen, eval_plant):
        p.close()


def test_training_halves_the_error_on_held_out_targets(trained):
    _, ctl, before, after, _ = trained
    assert ctl.steps == 40
    assert after["n_unseen"] == 0
    assert after["mean_px"] < 0.5 * before["mean_px"], (before["mean_px"], after["mean_px"])
    assert after["mean_mm"] < 0.5 * before["mean_mm"]


def test_feedback_corrections_of_eq3_reduce_the_coarse_error(trained):
    settings, ctl, _, _, plant = trained
    gen = make_targets(settings)
    try:
        targets = gen.sample(4, seed=997)
    finally:
        gen.close()
    coarse, final = [], []
    for px in targets.pixels:
        reach = ctl.reach(plant, px, n_corrections=3, n_average=3)
        coarse.append(reach.errors_px[0])
        final.append(reach.final_error_px)
    assert np.mean(final) < 0.7 * np.mean(coarse), (coarse, final)


def test_saved_controller_reloads_to_identical_predictions(trained, tmp_path):
    settings, ctl, _, _, plant = trained
    path = save_controller(tmp_path / "trn.npz", ctl, settings, seed=0)
    clone, meta = load_controller(path, plant=plant)
    assert meta["kind"] == "trn" and meta["steps"] == 40 and "versions" in meta
    rng = np.random.default_rng(0)
    for u in rng.uniform(60, 200, (20, 4)):
        np.testing.assert_array_equal(clone.map.predict(u[None, :]), ctl.map.predict(u[None, :]))
        np.testing.assert_array_equal(clone.map.predict(u[None, :], 5), ctl.map.predict(u[None, :], 5))
        np.testing.assert_array_equal(clone.map.local_jacobian(u), ctl.map.local_jacobian(u))


@pytest.mark.parametrize("jacobians", [True, False])
def test_continued_learning_updates_the_jacobians_only_when_asked(trained, tmp_path, jacobians):
    """``continued_jacobians = False``: use teaches theta (and the offset), never A."""
    settings, ctl, _, _, plant = trained
    clone, _ = load_controller(save_controller(tmp_path / "trn.npz", ctl, settings, seed=0), plant=plant)
    clone.settings["controller"].update(continued_jacobians=jacobians, tolerance_px=0.0)
    gen = make_targets(settings)
    try:
        target = gen.sample(1, seed=31).pixels[0]
    finally:
        gen.close()
    jac0, theta0 = clone.map.jacobian_.copy(), clone.map.theta_.copy()
    reach = clone.reach(plant, target, n_corrections=2, learn=True)
    assert reach.n_corrections >= 1
    assert not np.array_equal(clone.map.theta_, theta0)
    assert np.array_equal(clone.map.jacobian_, jac0) != jacobians
