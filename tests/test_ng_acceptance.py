"""Acceptance of the topology representing network on Schulten & Zeller's Figs. 2 and 3 (slow: run with -m slow)."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.graph import (edge_precision_recall, graph_topographic_error,
                             induced_delaunay_edges, mean_degree, path_length, shortest_path,
                             smooth_path)
from cortexsim.manifolds import HeterogeneousManifold, MouseRoom
from cortexsim.models.trn import TopologyRepresentingNetwork


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(5))
def test_fig3_manifold_graph_is_the_induced_delaunay(cpu, seed):
    man = HeterogeneousManifold()
    m = TopologyRepresentingNetwork(200, n_steps=40_000, random_state=seed).fit(man)
    w, e = m.cluster_centers_, m.edges_
    x = man.sample(400_000, np.random.default_rng(1000 + seed))
    p, r = edge_precision_recall(e, induced_delaunay_edges(w, x))
    assert p >= 0.97 and r >= 0.90
    part = man.part_of(w)
    assert np.all(part[e[:, 0]] == part[e[:, 1]])
    assert graph_topographic_error(w, e, x[:100_000]) <= 0.005
    deg = [mean_degree(e, 200, np.flatnonzero(part == k)) for k in range(4)]
    assert deg[0] > deg[1] > deg[2] and abs(deg[2] - 2) < 0.3 and abs(deg[3] - 2) < 0.3


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(5))
def test_fig2_mouse_plans_a_free_short_path(cpu, seed):
    room = MouseRoom()
    walk = room.random_walk(300_000, np.random.default_rng(seed), step=0.05)
    m = TopologyRepresentingNetwork(600, n_steps=len(walk), random_state=seed).partial_fit(walk)
    w, e = m.cluster_centers_, m.edges_
    start, goal = np.array([0.05, 0.05]), np.array([0.92, 0.92])
    path, _ = shortest_path(w, e, start, goal)
    route = smooth_path(w, e, np.vstack([start, w[path], goal]))
    assert room.path_is_free(route)
    assert path_length(route) <= 1.10 * room.shortest_path_length(start, goal)
