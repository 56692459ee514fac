"""Euclidean minimum spanning tree from a graph's edges.

The EMST's edges are a subset of the Delaunay triangulation's (Shamos 1978),
so the minimum spanning tree of a graph that contains the Delaunay edges,
weighted by length, is the EMST of the points: O(E log E) with E = O(N)
edges instead of the N^2 of the complete graph.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import minimum_spanning_tree

from .edges import canonical_edges, to_sparse


def minimum_spanning_tree_edges(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Edges (canonical (E, 2)) of the minimum spanning forest of the graph, weighted by length."""
    p = np.asarray(points, np.float64)
    tree = minimum_spanning_tree(to_sparse(edges, p.shape[0], p)).tocoo()
    return canonical_edges(np.stack([tree.row, tree.col], 1))
