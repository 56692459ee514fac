"""Local dimension of the data manifold per unit, from the graph.

Two estimates:

``degree``
    The degree of a unit, averaged over itself and its neighbours, read
    against the mean degree of a Poisson-Delaunay graph in d dimensions:
    2 (d = 1, a chain), 6 (d = 2), 2 + 48 pi^2 / 35 = 15.54 (d = 3,
    Meijering 1953), interpolated linearly in between.  Units at the rim of a
    part have fewer neighbours, so small parts read low.
``simplex``
    One less than the size of the largest clique (simplex) holding the unit,
    capped at the ambient dimension: 1 on a chain, 2 on a triangulated
    surface, 3 in a tetrahedral foam (where 5-cliques of three tetrahedra
    round an edge are common, hence the cap).
"""

from __future__ import annotations

import numpy as np

from .edges import canonical_edges, to_sparse

POISSON_DELAUNAY_DEGREE = {0: 0.0, 1: 2.0, 2: 6.0, 3: 2.0 + 48.0 * np.pi ** 2 / 35.0}


def degrees(edges: np.ndarray, n_nodes: int) -> np.ndarray:
    """Number of edges at each node."""
    e = canonical_edges(edges)
    return np.bincount(e.ravel(), minlength=n_nodes)


def mean_degree(edges: np.ndarray, n_nodes: int, nodes: np.ndarray | None = None) -> float:
    """Mean degree over ``nodes`` (all by default); NaN for an empty selection."""
    deg = degrees(edges, n_nodes)
    sel = deg if nodes is None else deg[np.asarray(nodes)]
    return float(sel.mean()) if sel.size else float("nan")


def local_dimension(edges: np.ndarray, n_nodes: int, method: str = "degree",
                    ambient_dim: int = 3) -> np.ndarray:
    """Estimated manifold dimension at each unit (float for ``degree``, int for ``simplex``)."""
    e = canonical_edges(edges)
    if method == "degree":
        a = to_sparse(e, n_nodes)
        deg = np.asarray(a.sum(axis=1)).ravel()
        smooth = (deg + a @ deg) / (1.0 + deg)
        table_d = np.array(sorted(POISSON_DELAUNAY_DEGREE))
        table_k = np.array([POISSON_DELAUNAY_DEGREE[d] for d in table_d])
        return np.interp(smooth, table_k, table_d.astype(float), right=float(table_d[-1]))
    if method == "simplex":
        from .interpolate import graph_simplices

        dim = np.zeros(n_nodes, np.int64)
        for m, group in enumerate(graph_simplices(e, n_nodes, ambient_dim + 2), start=2):
            if len(group):
                dim[np.unique(group)] = min(m - 1, ambient_dim)
        return dim
    raise ValueError(f"method must be 'degree' or 'simplex', got {method!r}")
