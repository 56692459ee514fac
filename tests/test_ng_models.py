"""NeuralGas and TopologyRepresentingNetwork: the model face and known answers."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.models.neural_gas import NeuralGas
from cortexsim.models.trn import TopologyRepresentingNetwork


def clustered(n=3000, seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.random((6, 3)) * 10
    return (centres[rng.integers(0, 6, n)] + rng.random((n, 3))).astype(np.float32)


def test_fit_predict_and_distortion(cpu):
    x = clustered()
    m = NeuralGas(30, n_steps=6000, random_state=0).fit(x)
    w = m.cluster_centers_
    assert w.shape == (30, 3)
    nearest = np.argmin(((x[:, None] - w[None]) ** 2).sum(2), axis=1)
    np.testing.assert_array_equal(m.predict(x), nearest)
    start = NeuralGas(30, n_steps=1, random_state=0, epsilon=1e-9).fit(x)
    assert m.distortion(x) < 0.2 * start.distortion(x)
    assert m.distortion(x) == pytest.approx(np.mean(np.min(((x[:, None] - w[None]) ** 2).sum(2), 1)), rel=1e-5)


def test_chunking_and_resume_do_not_change_the_run(cpu):
    x = clustered()
    kw = dict(n_units=20, n_steps=9000, random_state=5)
    whole = NeuralGas(**kw).fit(x).cluster_centers_
    from cortexsim.features.base import ArraySource

    src = ArraySource(x)
    a = NeuralGas(chunk_size=777, **kw)  # odd chunks cross the stimulus blocks
    a.initialize(src)  # what fit() does before training
    a.train_steps(src, 5000)
    b = NeuralGas(**kw)
    b.set_state(a.get_state(), src)
    b.train_steps(src, 4000)
    np.testing.assert_array_equal(b.cluster_centers_, whole)


def test_serial_and_parallel_modes_agree(cpu):
    x = clustered(800)
    kw = dict(n_units=25, n_steps=1500, random_state=2)
    a = TopologyRepresentingNetwork(kernel_mode="serial", **kw).fit(x)
    b = TopologyRepresentingNetwork(kernel_mode="parallel", **kw).fit(x)
    np.testing.assert_allclose(a.cluster_centers_, b.cluster_centers_, atol=1e-6)
    np.testing.assert_array_equal(a.edges_, b.edges_)


def test_batch_neural_gas_reaches_kmeans_quality(cpu):
    from sklearn.cluster import KMeans

    x = clustered(2000)
    m = NeuralGas(12, algorithm="batch", n_epochs=25, lam=(6.0, 0.01), random_state=0).fit(x)
    km = KMeans(12, n_init=10, random_state=0).fit(x)
    assert m.distortion(x) <= 1.02 * km.inertia_ / len(x)


def test_trn_graph_exports(cpu):
    import networkx as nx

    rng = np.random.default_rng(0)
    x = rng.random((3000, 2)).astype(np.float32)
    m = TopologyRepresentingNetwork(40, n_steps=8000, random_state=1).fit(x)
    e = m.edges_
    assert e.ndim == 2 and e.shape[1] == 2 and e.dtype.kind == "i"
    assert np.all(e[:, 0] < e[:, 1]) and len(np.unique(e, axis=0)) == len(e)
    a = m.to_sparse()
    w = m.cluster_centers_
    assert a.nnz == 2 * len(e)
    np.testing.assert_allclose(a[e[:, 0], e[:, 1]].A1, np.linalg.norm(w[e[:, 0]] - w[e[:, 1]], axis=1), rtol=1e-6)
    g = m.to_networkx()
    assert isinstance(g, nx.Graph) and g.number_of_edges() == len(e) and g.number_of_nodes() == 40
    # an edge ages only when an endpoint wins, and is removed there once older than T(t):
    # with T rising to T_f no surviving edge is older than T_f, and edges do age
    ages = m.edge_ages_
    assert ages.min() >= 0 and 0 < ages.max() <= m.lifetime_schedule_.final
    assert m.topographic_error(x) < 0.05
    state = m.get_state()
    m2 = TopologyRepresentingNetwork(40, n_steps=8000)
    m2.set_state(state)
    np.testing.assert_array_equal(m2.edges_, e)


@pytest.mark.parametrize("kw, field", [
    (dict(n_units=0), "n_units"), (dict(epsilon=(2.0, 0.1)), "epsilon"), (dict(lam=-1.0), "lam"),
    (dict(init="grid"), "init"), (dict(tol=0.0), "tol"), (dict(algorithm="sgd"), "algorithm"),
])
def test_bad_parameters_name_the_field(kw, field):
    with pytest.raises(ConfigError) as err:
        NeuralGas(**kw).fit(clustered(50))
    assert err.value.field == field


def test_trn_refuses_too_many_units_and_bad_lifetime():
    with pytest.raises(ConfigError, match="n_units"):
        TopologyRepresentingNetwork(100_000, edge_storage="dense").fit(clustered(50))
    with pytest.raises(ConfigError, match="n_units"):  # the slots are linear in N, the memory check still holds
        TopologyRepresentingNetwork(10 ** 11).fit(clustered(50))
    with pytest.raises(ConfigError, match="edge_storage"):
        TopologyRepresentingNetwork(10, edge_storage="sparse").fit(clustered(50))
    with pytest.raises(ConfigError, match="lifetime"):
        TopologyRepresentingNetwork(10, lifetime=(0, 5)).fit(clustered(50))
