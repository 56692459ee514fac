"""Graph tools against exact geometry (scipy.spatial / scipy.sparse.csgraph / networkx)."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial.distance import cdist

from cortexsim.graph import (GraphInterpolator, astar_path, canonical_edges, delaunay_edges,
                             edge_precision_recall, graph_topographic_error, greedy_knn,
                             greedy_nearest, induced_delaunay_edges, local_dimension, mean_degree,
                             minimum_spanning_tree_edges, shortest_path, smooth_path, to_sparse)


@pytest.fixture(params=[2, 3])
def cloud(request):
    rng = np.random.default_rng(request.param)
    return rng.random((150, request.param))


def test_greedy_search_on_delaunay_finds_exact_nearest_every_time(cloud):
    e = delaunay_edges(cloud)
    q = np.random.default_rng(7).uniform(-0.2, 1.2, (400, cloud.shape[1]))
    exact = np.argmin(cdist(q, cloud), axis=1)
    for start in (0, 77):
        found, _ = greedy_nearest(cloud, e, q, start=start)
        np.testing.assert_array_equal(found, exact)
    knn = greedy_knn(cloud, e, q[:100], k=6, start=3)
    np.testing.assert_array_equal(knn, np.argsort(cdist(q[:100], cloud), axis=1)[:, :6])


def test_greedy_search_can_fail_without_the_delaunay_edges():
    # a path graph along x: from the left end, the walk stops at a local minimum
    p = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 5.0], [3.0, 0.0]])
    found, _ = greedy_nearest(p, [[0, 1], [1, 2], [2, 3]], [[3.0, 0.1]], start=0)
    assert found[0] == 1


def test_mst_from_delaunay_equals_mst_of_complete_graph(cloud):
    full = minimum_spanning_tree(cdist(cloud, cloud)).tocoo()
    ref = canonical_edges(np.stack([full.row, full.col], 1))
    got = minimum_spanning_tree_edges(cloud, delaunay_edges(cloud))
    np.testing.assert_array_equal(got, ref)


@pytest.mark.parametrize("dim", [2, 3])
def test_interpolation_reproduces_a_linear_function(dim):
    rng = np.random.default_rng(11)
    p = rng.random((80, dim))
    a, c = rng.normal(size=dim), 0.7
    f = GraphInterpolator(p, delaunay_edges(p), p @ a + c)
    from scipy.spatial import Delaunay

    q = rng.random((300, dim))
    q = q[Delaunay(p).find_simplex(q) >= 0]  # inside the convex hull
    np.testing.assert_allclose(f(q), q @ a + c, atol=1e-9)
    np.testing.assert_allclose(f(p), p @ a + c, atol=1e-9)  # at the units: the given values


def test_interpolation_on_a_curve_in_space_follows_the_chain():
    t = np.linspace(0, 1, 30)
    p = np.stack([t, np.sin(3 * t), np.zeros_like(t)], 1)
    chain = np.stack([np.arange(29), np.arange(1, 30)], 1)
    f = GraphInterpolator(p, chain, t)
    mid = 0.5 * (p[:-1] + p[1:])
    np.testing.assert_allclose(f(mid), 0.5 * (t[:-1] + t[1:]), atol=1e-12)


def test_shortest_path_dijkstra_astar_and_networkx_agree(cloud):
    e = delaunay_edges(cloud)
    g = nx.Graph()
    for i, j in e:
        g.add_edge(int(i), int(j), weight=float(np.linalg.norm(cloud[i] - cloud[j])))
    for s, t in [(0, 1), (5, 120), (33, 149)]:
        path, length = shortest_path(cloud, e, s, t)
        path_a, length_a = astar_path(cloud, e, s, t)
        ref = nx.shortest_path_length(g, s, t, weight="weight")
        assert length == pytest.approx(ref) and length_a == pytest.approx(ref)
        assert path[0] == s and path[-1] == t
        assert all(g.has_edge(int(a), int(b)) for a, b in zip(path[:-1], path[1:]))
    # from points: the legs to the nearest units count
    a, b = cloud[0] + 0.01, cloud[5] - 0.01
    path, length = shortest_path(cloud, e, a, b, method="astar")
    assert length == pytest.approx(shortest_path(cloud, e, 0, 5)[1] + np.linalg.norm(a - cloud[0])
                                   + np.linalg.norm(b - cloud[5]))


def test_unreachable_goal_has_infinite_length():
    p = np.array([[0.0, 0], [1, 0], [5, 0], [6, 0]])
    for method in ("dijkstra", "astar"):
        path, length = shortest_path(p, [[0, 1], [2, 3]], 0, 3, method=method)
        assert path.size == 0 and length == np.inf


def test_smooth_path_shortcuts_inside_triangles_only():
    # a fine triangulated square: a zigzag between opposite corners becomes the diagonal
    g = np.stack(np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6)), -1).reshape(-1, 2)
    g = g + np.random.default_rng(0).normal(0, 1e-3, g.shape)
    e = delaunay_edges(g)
    path, _ = shortest_path(g, e, 0, 35)
    smooth = smooth_path(g, e, g[path])
    assert len(smooth) == 2
    # an L-shaped region: the shortcut across the missing quadrant is refused
    keep = ~((g[:, 0] > 0.5) & (g[:, 1] > 0.5))
    idx = np.flatnonzero(keep)
    sub = g[idx]
    tri = delaunay_edges(sub)
    lengths = np.linalg.norm(sub[tri[:, 0]] - sub[tri[:, 1]], axis=1)
    tri = tri[lengths < 0.3]  # drop the hull edges across the missing quadrant
    top_right = [int(np.argmin(np.linalg.norm(sub - q, axis=1))) for q in ([0.4, 1.0], [1.0, 0.4])]
    path, _ = shortest_path(sub, tri, top_right[0], top_right[1])
    smooth = smooth_path(sub, tri, sub[path])
    assert len(smooth) > 2


def test_induced_delaunay_is_subset_of_delaunay_and_precision_recall():
    rng = np.random.default_rng(5)
    units = rng.random((50, 3))
    samples = rng.random((20000, 3))
    ref = induced_delaunay_edges(units, samples)
    dt = delaunay_edges(units)
    p, r = edge_precision_recall(ref, dt)
    assert p == 1.0 and 0.5 < r < 1.0
    half = ref[::2]
    p, r = edge_precision_recall(half, ref)
    assert p == 1.0 and r == pytest.approx(len(half) / len(ref))
    keys = set(map(tuple, ref.tolist()))
    non_edge = next((i, j) for i in range(50) for j in range(i + 1, 50) if (i, j) not in keys)
    p, r = edge_precision_recall(np.vstack([ref, [non_edge]]), ref)
    assert r == 1.0 and p == pytest.approx(len(ref) / (len(ref) + 1))
    assert graph_topographic_error(units, ref, samples) == 0.0
    assert graph_topographic_error(units, np.zeros((0, 2), int), samples) == 1.0


def test_local_dimension_and_degree():
    chain = np.stack([np.arange(99), np.arange(1, 100)], 1)
    assert mean_degree(chain, 100) == pytest.approx(2 * 99 / 100)
    assert np.median(local_dimension(chain, 100)) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    plane = rng.random((400, 2))
    d2 = local_dimension(delaunay_edges(plane), 400)
    vol = rng.random((600, 3))
    d3 = local_dimension(delaunay_edges(vol), 600)
    assert 1.7 < np.median(d2) < 2.3 and 2.5 < np.median(d3) <= 3.0
    assert np.all(local_dimension(chain, 100, method="simplex") == 1)
    assert np.median(local_dimension(delaunay_edges(plane), 400, method="simplex")) == 2


def test_to_sparse_is_symmetric_with_lengths():
    p = np.array([[0.0, 0], [3, 4], [3, 0]])
    a = to_sparse([[1, 0], [0, 2], [0, 2]], 3, p).toarray()
    np.testing.assert_allclose(a, a.T)
    assert a[0, 1] == 5.0 and a[0, 2] == 3.0 and a[1, 2] == 0.0
