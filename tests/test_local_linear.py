"""LocalLinearMap: per-unit outputs and Jacobians learned by Widrow-Hoff with cooperation."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.models.local_linear import LocalLinearMap


def _linear_plant(rng, in_dim=3, out_dim=3):
    """x = B y + c, with a well-conditioned B."""
    B = rng.normal(size=(in_dim, out_dim)) + 2.0 * np.eye(in_dim, out_dim)
    c = rng.normal(size=in_dim)
    return B, c


def _fresh(n_units=20, in_dim=3, out_dim=3, cooperation="rank", n_steps=400, seed=0, **kw):
    m = LocalLinearMap(n_units, in_dim, out_dim, cooperation=cooperation, n_steps=n_steps,
                       random_state=seed, arch="cpu", **kw)
    rng = np.random.default_rng(seed)
    return m.initialize(rng.uniform(-1, 1, (n_units, in_dim)), np.zeros(out_dim), np.zeros((out_dim, in_dim)))


def test_jacobian_converges_to_inverse_of_linear_plant():
    rng = np.random.default_rng(1)
    B, c = _linear_plant(rng)
    m = _fresh(n_units=8, coop_range=(5.0, 2.0))
    for _ in range(1000):
        dy = rng.normal(size=3)
        m.learn(rng.uniform(-1, 1, 3), dx=B @ dy, dy=dy, adapt=False)
    err = np.abs(m.jacobian_ - np.linalg.inv(B)[None]).max()
    assert err < 1e-3, err


def test_jacobian_of_redundant_camera_space_inverts_on_the_plant_subspace():
    # 4 camera coordinates of a 3-DoF arm: the inputs lie on a 3-D subspace, and A B -> I there.
    rng = np.random.default_rng(2)
    B, c = _linear_plant(rng, in_dim=4, out_dim=3)
    m = _fresh(n_units=8, in_dim=4, coop_range=(5.0, 2.0))
    for _ in range(1000):
        dy = rng.normal(size=3)
        m.learn(rng.uniform(-1, 1, 4), dx=B @ dy, dy=dy, adapt=False)
    assert np.abs(m.jacobian_ @ B - np.eye(3)).max() < 1e-3


def test_outputs_learn_the_plant_inverse_from_observed_pairs():
    rng = np.random.default_rng(3)
    B, c = _linear_plant(rng)
    m = _fresh(n_units=10, coop_range=(10.0, 2.0), theta_epsilon=(0.8, 0.3), jacobian_epsilon=(0.8, 0.3))
    for _ in range(1000):
        y0 = rng.uniform(-0.5, 0.5, 3)
        x0 = B @ y0 + c
        dy = rng.normal(scale=0.1, size=3)
        m.learn(x0 + rng.normal(scale=0.05, size=3), x0=x0, y0=y0, dx=B @ dy, dy=dy)
    for _ in range(10):
        y = rng.uniform(-0.4, 0.4, 3)
        np.testing.assert_allclose(m.predict((B @ y + c)[None, :])[0], y, atol=2e-3)


def test_without_cooperation_only_the_winner_learns():
    m = _fresh(cooperation="none")
    before = m.jacobian_.copy()
    x = np.array([0.2, -0.1, 0.3])
    winner = m.nearest(x)[0]
    h = m.learn(x, dx=np.array([1.0, 0, 0]), dy=np.array([0.5, 0, 0]), adapt=False)
    changed = np.nonzero(np.any(m.jacobian_ != before, axis=(1, 2)))[0]
    assert changed.tolist() == [winner]
    assert h[winner] == 1.0 and h.sum() == 1.0


def test_cooperation_decays_with_rank_and_narrows_over_training():
    m = _fresh(coop_range=(8.0, 0.1), n_steps=100)
    x = np.zeros(3)
    order = np.argsort(np.sum((m.centers_ - x) ** 2, axis=1))
    h_start = m.neighbourhood(x, 8.0)[order]
    assert np.all(np.diff(h_start) <= 0) and h_start[5] > 0.3
    for _ in range(100):
        m.learn(x, adapt=False)
    h_end = m.learn(x, adapt=False)[order]  # past t_max: the final range
    assert h_end[0] == 1.0 and h_end[1] < 1e-4


def test_graph_cooperation_reaches_only_connected_units():
    m = _fresh(n_units=12, cooperation="graph", coop_range=2.0)
    rng = np.random.default_rng(4)
    for _ in range(200):  # let the competitive Hebbian rule build edges
        m.adapt_prototypes(rng.uniform(-1, 1, 3))
    x = rng.uniform(-1, 1, 3)
    h = m.neighbourhood(x, 2.0)
    winner = m.nearest(x)[0]
    edges = m.gas_.edges_
    neighbours = set(edges[edges[:, 0] == winner, 1]) | set(edges[edges[:, 1] == winner, 0])
    assert h[winner] == 1.0
    for j in neighbours:
        assert h[j] == pytest.approx(np.exp(-0.5))


def test_moving_prototypes_keep_the_local_maps():
    m = _fresh()
    rng = np.random.default_rng(5)
    m.jacobian_[:] = rng.normal(size=m.jacobian_.shape)
    m.theta_[:] = rng.normal(size=m.theta_.shape)
    # What each unit's linear map says at a fixed point, before and after the prototypes move.
    p = np.array([0.1, 0.2, -0.3])
    before = m.theta_ + np.einsum("kmd,kd->km", m.jacobian_, p - m.centers_)
    m.adapt_prototypes(np.array([0.9, 0.9, 0.9]))
    after = m.theta_ + np.einsum("kmd,kd->km", m.jacobian_, p - m.centers_)
    np.testing.assert_allclose(after, before, atol=1e-5)


def test_state_round_trip_gives_identical_predictions():
    rng = np.random.default_rng(6)
    B, c = _linear_plant(rng)
    m = _fresh()
    for _ in range(30):
        dy = rng.normal(size=3)
        y0 = rng.normal(size=3)
        m.learn(B @ y0 + c, x0=B @ y0 + c, y0=y0, dx=B @ dy, dy=dy)
    clone = LocalLinearMap(20, 3, 3, n_steps=400, random_state=0, arch="cpu")
    clone.set_state(m.get_state())
    x = rng.uniform(-1, 1, (10, 3))
    np.testing.assert_array_equal(clone.predict(x, 3), m.predict(x, 3))
    assert clone.t_ == m.t_


@pytest.mark.parametrize("kw", [{"cooperation": "all"}, {"theta_epsilon": (1.5, 0.1)}, {"n_units": 0}])
def test_bad_parameters_name_the_field(kw):
    with pytest.raises(ConfigError):
        LocalLinearMap(**{"n_units": 5, **kw}).fit(np.zeros((10, 3)), np.zeros((10, 3)))


def test_rate_floor_keeps_continued_learning_from_freezing():
    """Past n_steps the schedules hold their final rates; a floor raises them (drift tracking)."""
    moved = {}
    for floor in (0.0, 0.5):
        m = _fresh(n_units=6, n_steps=5, theta_epsilon=(0.5, 1e-3), jacobian_epsilon=(0.5, 1e-3))
        m.t_ = 10
        x = m.centers_[0]
        before = m.theta_.copy()
        m.learn(x, x0=x, y0=np.ones(3), adapt=False, rate_floor=floor, coop_range=0.1)
        moved[floor] = np.abs(m.theta_ - before).max()
    assert moved[0.0] < 2e-3
    assert moved[0.5] == pytest.approx(0.5, rel=1e-6)
