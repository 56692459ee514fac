"""The edge-array convention and conversions to scipy.sparse and networkx."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def canonical_edges(edges) -> np.ndarray:
    """Edges as a sorted, duplicate-free (E, 2) int64 array with i < j (self-loops dropped)."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    e = np.sort(e, axis=1)
    e = e[e[:, 0] != e[:, 1]]
    if e.shape[0] == 0:
        return np.zeros((0, 2), np.int64)
    return np.unique(e, axis=0)


def edge_lengths(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Euclidean length ||w_i - w_j|| of each edge."""
    p = np.asarray(points, np.float64)
    e = np.asarray(edges, np.int64).reshape(-1, 2)
    return np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)


def to_sparse(edges: np.ndarray, n_nodes: int, points: np.ndarray | None = None) -> sp.csr_matrix:
    """Symmetric (N, N) CSR adjacency; entries are edge lengths when ``points`` is given, else 1.

    Zero-length edges get a tiny positive weight so that csgraph keeps them.
    """
    e = canonical_edges(edges)
    if points is None:
        wgt = np.ones(e.shape[0])
    else:
        wgt = np.maximum(edge_lengths(points, e), np.finfo(np.float64).tiny)
    rows = np.concatenate([e[:, 0], e[:, 1]])
    cols = np.concatenate([e[:, 1], e[:, 0]])
    return sp.csr_matrix((np.concatenate([wgt, wgt]), (rows, cols)), shape=(n_nodes, n_nodes))


def to_networkx(edges: np.ndarray, n_nodes: int, points: np.ndarray | None = None):
    """An undirected ``networkx.Graph`` with nodes 0..N-1 (attribute ``pos`` = w_i)
    and, with ``points``, edge attribute ``weight`` = length."""
    import networkx as nx

    g = nx.Graph()
    g.add_nodes_from(range(n_nodes))
    e = canonical_edges(edges)
    if points is None:
        g.add_edges_from(map(tuple, e.tolist()))
    else:
        p = np.asarray(points, np.float64)
        for k in range(n_nodes):
            g.nodes[k]["pos"] = p[k]
        for (i, j), d in zip(e.tolist(), edge_lengths(p, e)):
            g.add_edge(i, j, weight=float(d))
    return g


def adjacency_lists(edges: np.ndarray, n_nodes: int) -> list[np.ndarray]:
    """Neighbours of each node, as a list of int arrays (from the CSR structure)."""
    a = to_sparse(edges, n_nodes)
    return [a.indices[a.indptr[k]:a.indptr[k + 1]] for k in range(n_nodes)]
