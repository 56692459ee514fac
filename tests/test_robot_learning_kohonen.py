"""Kohonen sensory-motor controller (Schulten & Zeller eqs. [4]-[10]) and the model-based baseline."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.robot.controllers import build_controller, load_settings, make_plant, make_targets
from cortexsim.robot.controllers.evaluation import evaluate_controller
from cortexsim.robot.controllers.store import load_controller, save_controller
from cortexsim.robot.controllers.training import trial_rngs

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_learning_kohonen')

WORKSPACE = {"pressure_low": [-1.5, -1.5, -1.5], "pressure_high": [1.5, 1.5, 1.5], "settle_time": 2.0}


@pytest.fixture(scope="module")
def kohonen():
    settings = load_settings({"arm": {}, "workspace": WORKSPACE,
                              "controller": {"kind": "kohonen", "shape": [5, 5], "n_steps": 60,
                                             "sigma": [2.0, 0.7], "epsilon": [0.5, 0.05],
                                             "n_corrections": 4}})
    plant, gen = make_plant(settings, 1), make_targets(settings)
    ctl = build_controller(settings, 0, plant, gen)
    held_out = gen.sample(6, seed=998)
    eval_plant = make_plant(settings, 2)
    before = evaluate_controller(ctl, eval_plant, held_out)
    for k in range(60):
        ctl.train_trial(plant, None, trial_rngs(0, k)[1])
    after = evaluate_controller(ctl, eval_plant, held_out)
    yield settings, ctl, before, after, plant
    for p in (plant, gen, eval_plant):
        p.close()


def test_kohonen_controller_improves_with_exploration(kohonen):
    _, ctl, before, after, _ = kohonen
    assert ctl.steps == 60
    assert after["mean_mm"] < 0.8 * before["mean_mm"], (before["mean_mm"], after["mean_mm"])


def test_exploration_orders_the_motor_vectors_topographically(kohonen):
    # Eq. [7] with the neighbourhood of eq. [9]: neighbouring neurons end with similar
    # motor vectors, which the random initial values do not have.
    _, ctl, _, _, _ = kohonen
    v = np.array([ctl.motor_vector(j) for j in range(ctl.som.n_units)])
    grid = v.reshape(5, 5, 3)
    near = np.mean(np.linalg.norm(np.diff(grid, axis=1), axis=2))
    rng = np.random.default_rng(0)
    far = np.mean([np.linalg.norm(v[i] - v[j]) for i, j in rng.integers(0, 25, (300, 2))])
    assert near < 0.6 * far, (near, far)


def test_kohonen_reloads_identically(kohonen, tmp_path):
    settings, ctl, _, _, plant = kohonen
    clone, _ = load_controller(save_controller(tmp_path / "k.npz", ctl, settings, seed=0), plant=plant)
    u = np.random.default_rng(1).uniform(0, 1, (30, 7))
    np.testing.assert_array_equal(clone.som.predict(u), ctl.som.predict(u))
    np.testing.assert_array_equal(clone.som.weights_, ctl.som.weights_)


def test_model_based_baseline_reaches_targets():
    settings = load_settings({"arm": {}, "workspace": WORKSPACE, "controller": {"kind": "dls"}})
    plant, gen = make_plant(settings, 3), make_targets(settings)
    try:
        result = evaluate_controller(build_controller(settings, 0, plant), plant, gen.sample(3, seed=5))
    finally:
        plant.close()
        gen.close()
    # Within a few pixels; the mm error also holds depth, which the two cameras resolve worst.
    assert result["mean_px"] < 3.0 and result["mean_mm"] < 20.0
