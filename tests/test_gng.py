"""Growing neural gas: growth, the induced Delaunay graph, the model face."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.graph.delaunay import delaunay_edges, edge_precision_recall, induced_delaunay_edges
from cortexsim.models.gng import GrowingNeuralGas


def _square(n, seed):
    return np.random.default_rng(seed).random((n, 2)).astype(np.float32)


def test_grows_one_unit_per_insertion_up_to_the_cap():
    X = _square(20_000, 0)
    g = GrowingNeuralGas(max_units=30, insert_every=100, n_steps=1_000, random_state=1).fit(X)
    assert g.n_units_ == 2 + 1_000 // 100       # no removals on a convex square this early
    g = GrowingNeuralGas(max_units=30, insert_every=100, n_steps=6_000, random_state=1).fit(X)
    assert g.n_units_ == 30


def test_graph_is_the_induced_delaunay_graph_on_a_square():
    X = _square(40_000, 2)
    g = GrowingNeuralGas(max_units=60, n_steps=20_000, random_state=3).fit(X)
    units, edges = g.cluster_centers_, g.edges_
    assert (edges[:, 0] < edges[:, 1]).all()
    ref = induced_delaunay_edges(units, _square(200_000, 4))
    precision, recall = edge_precision_recall(edges, ref)
    assert precision > 0.9 and recall > 0.8, (precision, recall)
    # every learned edge the exact geometry admits is a Delaunay edge
    dl = {tuple(e) for e in delaunay_edges(units)}
    assert np.mean([tuple(e) in dl for e in edges]) > 0.9
    # and the units spread over the square: quantisation error near that of a 60-cell grid
    assert g.quantization_error(X[:5000]) < 0.08


def test_same_seed_same_network_and_state_round_trip():
    X = _square(5_000, 5)
    a = GrowingNeuralGas(max_units=20, n_steps=3_000, random_state=7).fit(X)
    b = GrowingNeuralGas(max_units=20, n_steps=3_000, random_state=7).fit(X)
    np.testing.assert_array_equal(a.cluster_centers_, b.cluster_centers_)
    np.testing.assert_array_equal(a.edges_, b.edges_)
    c = GrowingNeuralGas(max_units=20, n_steps=3_000, random_state=7)
    c.set_state(a.get_state())
    np.testing.assert_array_equal(c.predict(X[:100]), a.predict(X[:100]))


@pytest.mark.parametrize("kw,field", [(dict(max_units=1), "max_units"), (dict(eps_b=1.5), "eps_b"),
                                      (dict(insert_every=0), "insert_every"), (dict(decay=0.0), "decay")])
def test_bad_parameters_name_the_field(kw, field):
    with pytest.raises(ConfigError) as err:
        GrowingNeuralGas(**kw).fit(_square(50, 0))
    assert err.value.field == field
