"""Exact references for a learned graph: Delaunay and induced Delaunay edges.

The induced (masked) Delaunay triangulation of units w_i on a manifold M
(Martinetz & Schulten 1994) joins i and j iff some point v of M has w_i and
w_j as its two nearest units, i.e. the second-order Voronoi cell of (i, j)
meets M.  Estimated from many samples of M, it is a subset of the Delaunay
graph: for such a v, the ball around v through the second nearest unit holds
no other unit, and shrinking it towards that unit gives an empty ball through
both.
"""

from __future__ import annotations

import numpy as np

from ..kernels.bmu import find_bmus
from .edges import canonical_edges


def delaunay_edges(points: np.ndarray) -> np.ndarray:
    """All edges of ``scipy.spatial.Delaunay(points)``, as canonical (E, 2)."""
    from scipy.spatial import Delaunay

    p = np.asarray(points, np.float64)
    simplices = Delaunay(p).simplices
    m = simplices.shape[1]
    pairs = [simplices[:, [a, b]] for a in range(m) for b in range(a + 1, m)]
    return canonical_edges(np.concatenate(pairs))


def induced_delaunay_edges(units: np.ndarray, samples: np.ndarray, min_count: int = 1,
                           return_counts: bool = False):
    """Edges (first, second nearest unit) over ``samples`` of the manifold.

    ``min_count`` drops pairs seen fewer times (their second-order Voronoi
    cells meet M in a sliver the finite sample hardly resolves).
    """
    first, second, _ = find_bmus(units, samples)
    e = np.sort(np.stack([first, second], 1).astype(np.int64), axis=1)
    e = e[e[:, 0] != e[:, 1]]
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    keep = counts >= min_count
    if return_counts:
        return uniq[keep], counts[keep]
    return uniq[keep]


def _edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    e = canonical_edges(edges)
    return e[:, 0] * n + e[:, 1]


def edge_precision_recall(learned: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """Precision |L & R| / |L| and recall |L & R| / |R| of edge sets (1.0 for an empty denominator)."""
    n = int(max(np.max(learned, initial=-1), np.max(reference, initial=-1))) + 1
    lk, rk = _edge_keys(learned, n), _edge_keys(reference, n)
    both = np.intersect1d(lk, rk).size
    return (both / lk.size if lk.size else 1.0), (both / rk.size if rk.size else 1.0)


def graph_topographic_error(units: np.ndarray, edges: np.ndarray, samples: np.ndarray) -> float:
    """Fraction of samples whose nearest and second nearest units are not joined
    by an edge (the topographic error of Kiviluoto 1996, on the learned graph)."""
    first, second, _ = find_bmus(units, samples)
    n = np.asarray(units).shape[0]
    keys = _edge_keys(edges, n)
    lo, hi = np.minimum(first, second).astype(np.int64), np.maximum(first, second).astype(np.int64)
    return float(np.mean(~np.isin(lo * n + hi, keys)))
