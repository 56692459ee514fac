"""Piecewise-linear interpolation over a graph's simplices (Omohundro 1990).

The simplices are the cliques of the graph with up to D + 1 vertices (on a
Delaunay graph of points in general position in R^D: its triangles,
tetrahedra, ...).  A query x is located in a simplex near its nearest unit
and interpolated with its barycentric coordinates b,

    f(x) = sum_i b_i f(w_i),   sum_i b_i = 1,   sum_i b_i w_i = x (projected),

which reproduces a linear f exactly inside the triangulated region; the
seed notes that over a Delaunay triangulation the worst-case error of this
interpolation is smallest among triangulations.  Units of a lower-dimensional
part of the data (a surface in R^3) have lower-dimensional simplices: x is
projected onto the simplex's affine hull (least squares), and the simplex
containing the projection with the smallest residual wins.  Outside every
candidate simplex the one with the largest minimum barycentric coordinate is
used with its coordinates clipped to >= 0 (constant extrapolation at the rim).
"""

from __future__ import annotations

import numpy as np

from .edges import canonical_edges, to_networkx
from .search import _Walker


def graph_simplices(edges: np.ndarray, n_nodes: int, max_vertices: int) -> list[np.ndarray]:
    """All cliques with 2..max_vertices vertices, grouped by size: list index m-2 -> (S, m) array."""
    import networkx as nx

    g = to_networkx(edges, n_nodes)
    groups: dict[int, list[list[int]]] = {m: [] for m in range(2, max_vertices + 1)}
    for c in nx.enumerate_all_cliques(g):  # yields cliques by increasing size
        if len(c) > max_vertices:
            break
        if len(c) >= 2:
            groups[len(c)].append(sorted(c))
    return [np.asarray(groups[m], np.int64).reshape(-1, m) for m in range(2, max_vertices + 1)]


class GraphInterpolator:
    """f(x) interpolated linearly over the graph's simplices from values at the units.

    Parameters
    ----------
    points : (N, D) unit positions w_i.
    edges : (E, 2) graph edges (e.g. ``TopologyRepresentingNetwork.edges_``).
    values : (N,) or (N, K) function values at the units.
    tol : barycentric coordinates >= -tol count as inside.
    """

    def __init__(self, points: np.ndarray, edges: np.ndarray, values: np.ndarray, tol: float = 1e-9):
        self.points = np.asarray(points, np.float64)
        n, d = self.points.shape
        v = np.asarray(values, np.float64)
        self._scalar = v.ndim == 1
        self.values = v.reshape(n, -1)
        self.tol = float(tol)
        self.edges = canonical_edges(edges)
        self._walker = _Walker(self.points, self.edges)
        self._simplices = [s for s in graph_simplices(self.edges, n, d + 1) if len(s)]
        # simplices incident to each unit, per size
        self._incident = []
        for s in self._simplices:
            inc: list[list[int]] = [[] for _ in range(n)]
            for row, verts in enumerate(s):
                for u in verts:
                    inc[u].append(row)
            self._incident.append([np.asarray(r, np.int64) for r in inc])

    def _candidates(self, s: int):
        """Rows of the simplices incident to s or to a neighbour of s, per size."""
        ring = np.concatenate([[s], self._walker.indices[self._walker.indptr[s]:self._walker.indptr[s + 1]]])
        for group, inc in zip(self._simplices, self._incident):
            rows = np.unique(np.concatenate([inc[u] for u in ring]))
            if rows.size:
                yield group[rows]

    def _barycentric(self, verts: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Barycentric coordinates (S, m) of x's projection on each simplex, and the residuals."""
        p = self.points[verts]                      # (S, m, D)
        a = p[:, 1:, :] - p[:, :1, :]               # (S, m-1, D)
        r = x[None, :] - p[:, 0, :]                 # (S, D)
        gram = np.einsum("skd,sld->skl", a, a)
        rhs = np.einsum("skd,sd->sk", a, r)
        ok = np.abs(np.linalg.det(gram)) > 1e-14 * np.maximum(np.einsum("skk->s", gram), 1e-300) ** a.shape[1]
        c = np.zeros(rhs.shape)
        if ok.any():
            c[ok] = np.linalg.solve(gram[ok], rhs[ok][..., None])[..., 0]
        resid = np.linalg.norm(np.einsum("sk,skd->sd", c, a) - r, axis=1)
        resid[~ok] = np.inf  # degenerate (flat) simplices never win
        b = np.concatenate([1.0 - c.sum(axis=1, keepdims=True), c], axis=1)
        return b, resid

    def locate(self, x: np.ndarray, start: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The simplex (vertex indices) used for x and its barycentric coordinates."""
        x = np.asarray(x, np.float64)
        s, _ = self._walker.nearest(x, start)
        best = (np.inf, np.inf)
        choice = (np.array([s]), np.array([1.0]))
        fallback = (-np.inf, choice)
        for verts in self._candidates(s):
            b, resid = self._barycentric(verts, x)
            inside = b.min(axis=1) >= -self.tol
            for k in np.flatnonzero(inside):
                key = (resid[k], -verts.shape[1])  # smallest residual; then the highest dimension
                if key < best:
                    best, choice = key, (verts[k], b[k])
            k = int(np.argmax(np.where(np.isfinite(resid), b.min(axis=1), -np.inf)))
            if np.isfinite(resid[k]) and b[k].min() > fallback[0]:
                fallback = (b[k].min(), (verts[k], b[k]))
        if np.isfinite(best[0]):
            return choice
        verts, b = fallback[1]
        b = np.clip(b, 0.0, None)
        return verts, b / b.sum()

    def inside(self, X: np.ndarray, start: int = 0) -> np.ndarray:
        """Whether each row of ``X`` lies in a simplex of the graph of the full
        dimension D (where the graph covers space and interpolation does not extrapolate)."""
        x = np.atleast_2d(np.asarray(X, np.float64))
        d = self.points.shape[1]
        out = np.zeros(x.shape[0], bool)
        top = [k for k, g in enumerate(self._simplices) if g.shape[1] == d + 1]
        if not top:
            return out
        group, inc = self._simplices[top[0]], self._incident[top[0]]
        indptr, indices = self._walker.indptr, self._walker.indices
        for m, v in enumerate(x):
            s, _ = self._walker.nearest(v, start)
            start = s
            ring = np.concatenate([[s], indices[indptr[s]:indptr[s + 1]]])
            rows = np.unique(np.concatenate([inc[u] for u in ring]))
            if rows.size:
                b, resid = self._barycentric(group[rows], v)
                out[m] = bool(np.any((b.min(axis=1) >= -self.tol) & np.isfinite(resid)))
        return out

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Interpolated values at the rows of ``X`` (M, D): (M,) or (M, K)."""
        x = np.atleast_2d(np.asarray(X, np.float64))
        out = np.empty((x.shape[0], self.values.shape[1]))
        start = 0
        for m, v in enumerate(x):
            verts, b = self.locate(v, start)
            out[m] = b @ self.values[verts]
            start = int(verts[0])  # successive queries are often close: start the walk there
        return out[:, 0] if self._scalar else out
