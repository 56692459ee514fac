"""The competitive Hebbian rule on adjacency slots (memory linear in N) against the dense
matrix and tests/reference.py: identical edges and ages, overflow grown exactly."""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from cortexsim.kernels.chl_graph import AdjacencySlots, DenseEdges, edge_list_from_dense
from cortexsim.kernels.neural_gas import make_neural_gas_kernel
from cortexsim.kernels.select import ranks_needed
from cortexsim.models.trn import TopologyRepresentingNetwork


def _train(mode, graph, w0, x, lam, eps, life):
    import taichi as ti

    n, d = w0.shape
    K = ranks_needed(lam, 1e-4, n)
    kern = make_neural_gas_kernel(n, d, (0.0,) * d, mode, int(K.max()), True)
    w = ti.ndarray(ti.f32, (n, d))
    w.from_numpy(w0)
    schedule = np.stack([1.0 / lam, eps, life], 1).astype(np.float32)
    kw = np.zeros((len(x), 3), np.int32)
    kw[:, 0] = K
    kw_nd = ti.ndarray(ti.i32, kw.shape)
    kw_nd.from_numpy(kw)
    kern.train(w, x, schedule, kw_nd, graph, 0, len(x))
    return w.to_numpy(), graph.to_numpy(), kw_nd.to_numpy()


def _modes(arch):
    return ["serial", "parallel"] if arch == "cpu" else ["parallel"]  # lavapipe: see test_ng_kernels


# each mode compiles its own neural-gas kernels for both storages (~30 s cold): the parallel
# mode on the CPU, and the short edge life, run with -m slow
@pytest.mark.parametrize("mode", ["serial", pytest.param("parallel", marks=pytest.mark.slow)])
@pytest.mark.parametrize("n_units, life_value", [(60, 15.0), pytest.param(60, 0.5, marks=pytest.mark.slow)])
def test_slots_equal_dense_and_numpy_with_overflow(arch, mode, n_units, life_value):
    """Slots start at 2 per unit, so they overflow and grow many times during the run."""
    if mode not in _modes(arch):
        pytest.skip(f"the {mode} neural-gas kernel runs on cpu only (lavapipe: see test_ng_kernels)")
    rng = np.random.default_rng(3)
    T = 150 if arch == "cpu" else 60
    w0 = rng.random((n_units, 2)).astype(np.float32)
    x = rng.random((T, 2)).astype(np.float32)
    lam = np.geomspace(8.0, 0.3, T)
    eps = np.geomspace(0.5, 0.05, T)
    life = np.full(T, life_value)
    _, ref_age = ref.neural_gas_chl(w0, x, lam, eps, life, 1e-4)
    ref_edges = edge_list_from_dense(ref_age + 1)
    ws, es, kws = _train(mode, AdjacencySlots(n_units, slots=2), w0, x, lam, eps, life)
    wd, ed, kwd = _train(mode, DenseEdges(n_units), w0, x, lam, eps, life)
    np.testing.assert_array_equal(ws, wd)
    np.testing.assert_array_equal(kws, kwd)
    np.testing.assert_array_equal(es, ed)
    np.testing.assert_array_equal(es, ref_edges)
    if life_value > 1:
        assert len(ref_edges) > 0


def test_slots_round_trip_and_symmetry(cpu):
    rng = np.random.default_rng(0)
    n = 50
    pairs = {tuple(sorted(p)) for p in rng.integers(0, n, (200, 2)) if p[0] != p[1]}
    e = np.array(sorted(pairs), np.int64)
    e = np.concatenate([e, rng.integers(0, 30, (len(e), 1))], axis=1)
    g = AdjacencySlots(n)
    g.from_numpy(e)
    np.testing.assert_array_equal(g.to_numpy(), e)
    nbr, age, deg = g.nbr.to_numpy(), g.age.to_numpy(), g.deg.to_numpy()
    for i in range(n):  # every slot has its twin with the same age
        for s in range(deg[i]):
            j = nbr[i, s]
            back = np.flatnonzero(nbr[j, :deg[j]] == i)
            assert len(back) == 1 and age[j, back[0]] == age[i, s]
    with pytest.raises(ValueError):
        g.from_numpy(np.array([[3, 3, 0]]))


@pytest.mark.slow  # 6,000 steps of two 120-unit models: ~17 s cold
def test_trn_adjacency_equals_dense_after_seeded_training(cpu):
    """The model: same seed, both storages, identical prototypes, edges and ages; and the
    state of one restores into the other."""
    x = np.random.default_rng(4).random((2000, 3)).astype(np.float32)
    kw = dict(n_units=120, n_steps=6000, lifetime=(10.0, 60.0), random_state=5)
    a = TopologyRepresentingNetwork(edge_storage="adjacency", **kw).fit(x)
    b = TopologyRepresentingNetwork(edge_storage="dense", **kw).fit(x)
    np.testing.assert_array_equal(a.cluster_centers_, b.cluster_centers_)
    np.testing.assert_array_equal(a.edges_, b.edges_)
    np.testing.assert_array_equal(a.edge_ages_, b.edge_ages_)
    assert len(a.edges_) > 120
    c = TopologyRepresentingNetwork(edge_storage="dense", **kw)
    c.set_state(a.get_state())
    np.testing.assert_array_equal(c.edges_, a.edges_)
    a.train_steps(_src(x), 500)
    c.train_steps(_src(x), 500)
    np.testing.assert_array_equal(a.edges_, c.edges_)
    np.testing.assert_array_equal(a.edge_ages_, c.edge_ages_)


def _src(x):
    from cortexsim.features.base import ArraySource

    return ArraySource(x)
