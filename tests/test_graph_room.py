"""The mouse room's exact geometry (used to check planned paths) and the Fig. 3 manifold."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.manifolds import HeterogeneousManifold, MouseRoom


def test_shortest_path_length_known_answers():
    empty = MouseRoom(obstacles=())
    assert empty.shortest_path_length((0.1, 0.1), (0.9, 0.5)) == pytest.approx(np.hypot(0.8, 0.4))
    # a wall from the floor to y = 0.6 at x in [0.4, 0.6]: go over its top corners
    wall = MouseRoom(obstacles=((0.4, -0.1, 0.6, 0.6),))
    a, b = (0.1, 0.1), (0.9, 0.1)
    expected = np.hypot(0.3, 0.5) + 0.2 + np.hypot(0.3, 0.5)
    assert wall.shortest_path_length(a, b) == pytest.approx(expected)
    assert not wall.segment_is_free(a, b) and wall.segment_is_free((0.1, 0.7), (0.9, 0.7))
    assert wall.path_is_free([a, (0.4, 0.6), (0.6, 0.6), b])


def test_random_walk_stays_free_with_fixed_steps():
    room = MouseRoom()
    walk = room.random_walk(5000, np.random.default_rng(0), step=0.05)
    assert room.is_free(walk).all()
    np.testing.assert_allclose(np.linalg.norm(np.diff(walk, axis=0), axis=1), 0.05, rtol=1e-4)
    assert room.is_free(room.sample(2000, np.random.default_rng(1))).all()


def test_manifold_samples_lie_on_their_parts():
    m = HeterogeneousManifold()
    x, lab = m.sample_with_labels(20000, np.random.default_rng(0))
    d = m.part_distances(x)
    assert np.all(d[np.arange(len(x)), lab] < 1e-6)
    np.testing.assert_array_equal(m.part_of(x), lab)
    np.testing.assert_allclose(np.bincount(lab) / len(lab), np.array(m.weights) / sum(m.weights), atol=0.01)
    # the parts are apart: no point of one part is within 0.5 of another part
    other = d.copy()
    other[np.arange(len(x)), lab] = np.inf
    assert other.min() > 0.5
