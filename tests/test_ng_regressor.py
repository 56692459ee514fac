"""NeuralGasRegressor: neural gas + local linear maps (Martinetz, Berkovich & Schulten 1993).

Kernels are compiled per (units, inputs, outputs): the tests share two structures,
8 units with 1 input and 8 units with 2 inputs, one output.
"""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim import NeuralGasRegressor
from cortexsim.datasets import delay_embed, mackey_glass
from cortexsim.errors import ConfigError
from cortexsim.models.local_map_refine import nearest_units

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('ng_regressor')


def piecewise_linear(u: np.ndarray, k: int) -> np.ndarray:
    """A continuous function of k linear pieces of equal width on [-1, 1]."""
    knots = np.linspace(-1, 1, k + 1)
    slopes = np.array([1.5, -2.0, 0.5, 2.5, -1.0, 1.0])[:k]
    return np.interp(u, knots, np.concatenate([[0.0], np.cumsum(slopes * np.diff(knots))]))


@pytest.fixture(scope="module")
def line():
    x = np.random.default_rng(0).uniform(-1, 1, (500, 1))
    return x, 0.7 * x[:, 0] + 0.25


@pytest.fixture(scope="module")
def mackey_glass_6():
    """Mackey-Glass, inputs x(t), x(t - 6), target x(t + 6): 800 training and 400 test rows."""
    s = mackey_glass(1220, seed=0)
    x, y = delay_embed(s, dim=2, lag=6, horizon=6)
    return x[:800], y[:800], x[800:], y[800:], float(s.std())


def test_an_exactly_linear_target_is_fitted_to_float_precision(line):
    x, y = line
    online = NeuralGasRegressor(8, n_steps=3000, random_state=0, arch="cpu").fit(x, y)
    assert np.abs(online.predict(x) - y).max() < 2e-5  # float32 kernel
    assert online.score(x, y) > 1 - 1e-9
    refined = NeuralGasRegressor(8, n_steps=3000, refine=True, random_state=0, arch="cpu").fit(x, y)
    assert np.abs(refined.predict(x) - y).max() < 1e-9  # float64 least squares


def test_a_piecewise_linear_function_of_4_pieces_is_fitted_nearly_exactly_by_8_units(line):
    x = line[0]
    y = piecewise_linear(x[:, 0], 4)
    for refine in (False, True):
        m = NeuralGasRegressor(8, n_steps=3000, refine=refine, random_state=0, arch="cpu").fit(x, y)
        err = m.predict(x) - y
        # only the cells that straddle a knot are off, and only near it
        assert np.sqrt(np.mean(err ** 2)) / y.std() < 0.06, refine
    assert np.median(np.abs(err)) < 1e-4  # refined: a cell inside one piece is exact


def test_on_mackey_glass_the_local_maps_beat_a_constant_per_unit(mackey_glass_6):
    x, y, xt, yt, scale = mackey_glass_6
    m = NeuralGasRegressor(8, n_steps=3000, random_state=0, arch="cpu").fit(x, y)
    # the best constant per unit: the mean target of its Voronoi cell, on the same prototypes
    cell, cell_t = m.winners(x), m.winners(xt)
    const = np.array([y[cell == k].mean() if np.any(cell == k) else y.mean() for k in range(8)])
    nrmse = np.sqrt(np.mean((m.predict(xt) - yt) ** 2)) / scale
    nrmse_const = np.sqrt(np.mean((const[cell_t] - yt) ** 2)) / scale
    assert nrmse < 0.9 * nrmse_const, (nrmse, nrmse_const)


def test_the_kernel_runs_the_numpy_rule(mackey_glass_6):
    x, y = mackey_glass_6[:2]
    kw = dict(n_steps=400, coop_range=(3.0, 0.5), random_state=1)
    fast = NeuralGasRegressor(8, arch="cpu", **kw).fit(x, y)
    ref = NeuralGasRegressor(8, engine="numpy", **kw).fit(x, y)
    np.testing.assert_allclose(fast.cluster_centers_, ref.cluster_centers_, atol=1e-5)
    np.testing.assert_allclose(fast.theta_, ref.theta_, atol=1e-5)
    np.testing.assert_allclose(fast.jacobian_, ref.jacobian_, atol=1e-3)
    moved = np.abs(ref.cluster_centers_ - x[np.random.default_rng([1, 1]).choice(800, 8)]).max()
    assert moved > 1e-2  # the prototypes did learn


@pytest.mark.parametrize("partition", ["kmeans", "som"])
def test_fixed_partitions_keep_their_prototypes(partition, line):
    x, y = line
    m = NeuralGasRegressor(8, partition=partition, n_steps=3000, random_state=0, arch="cpu").fit(x, y)
    if partition == "kmeans":
        from sklearn.cluster import KMeans

        ref = KMeans(8, n_init=1, random_state=0).fit(x).cluster_centers_
        np.testing.assert_allclose(m.cluster_centers_, ref, atol=1e-6)
    assert np.abs(m.predict(x) - y).max() < 2e-5  # a line is a line on any partition


def test_multi_output_columns_are_independent_fits(line):
    x, y = line
    one = NeuralGasRegressor(6, n_steps=300, engine="numpy", random_state=0).fit(x, y)
    two = NeuralGasRegressor(6, n_steps=300, engine="numpy", random_state=0).fit(x, np.stack([y, -2 * y], 1))
    assert one.predict(x).shape == (500,) and two.predict(x).shape == (500, 2)
    np.testing.assert_allclose(two.predict(x)[:, 0], one.predict(x), atol=1e-12)


def test_nearest_units_ranks_like_argsort():
    rng = np.random.default_rng(2)
    c, x = rng.normal(size=(30, 3)), rng.normal(size=(100, 3))
    d = np.sum((x[:, None] - c[None]) ** 2, -1)
    np.testing.assert_array_equal(nearest_units(c, x, 5), np.argsort(d, axis=1, kind="stable")[:, :5])


@pytest.mark.parametrize("kw", [{"partition": "pca"}, {"n_units": 0}, {"theta_epsilon": (2.0, 0.1)},
                                {"jacobian_rule": "newton"}, {"engine": "torch"}, {"refine": "yes"}])
def test_bad_parameters_name_the_field(kw):
    field = next(iter(kw))
    with pytest.raises(ConfigError) as err:
        NeuralGasRegressor(**{"n_units": 4, **kw}).fit(np.zeros((10, 2)), np.zeros(10))
    assert err.value.field == field
