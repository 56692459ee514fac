"""Nearest-neighbour and k-nearest-neighbour search by walking a graph.

Greedy walk: from a start unit, move to the neighbour nearest the query
while one is nearer than the current unit.  On a Delaunay graph the walk ends
at the exact nearest unit: if p is not the nearest, the segment from p to the
query leaves p's Voronoi cell through a facet shared with a Delaunay
neighbour r, and |q - r| < |q - p|.  The k nearest then follow by best-first
expansion from it, exact on a Delaunay graph because the i-th nearest unit is
a Delaunay neighbour of one of the first i - 1 (shrink the ball around q
through it about that point until one nearer unit is left on its boundary).
"""

from __future__ import annotations

import heapq

import numpy as np

from .edges import to_sparse


class _Walker:
    def __init__(self, points: np.ndarray, edges: np.ndarray):
        self.p = np.asarray(points, np.float64)
        a = to_sparse(edges, self.p.shape[0])
        self.indptr, self.indices = a.indptr, a.indices

    def nearest(self, q: np.ndarray, start: int) -> tuple[int, int]:
        cur = int(start)
        dcur = float(np.sum((self.p[cur] - q) ** 2))
        visited = 1
        while True:
            nb = self.indices[self.indptr[cur]:self.indptr[cur + 1]]
            if nb.size == 0:
                return cur, visited
            d = np.sum((self.p[nb] - q) ** 2, axis=1)
            visited += nb.size
            k = int(np.argmin(d))
            if d[k] >= dcur:
                return cur, visited
            cur, dcur = int(nb[k]), float(d[k])

    def knn(self, q: np.ndarray, k: int, start: int) -> np.ndarray:
        s, _ = self.nearest(q, start)
        seen = {s}
        heap = [(float(np.sum((self.p[s] - q) ** 2)), s)]
        out: list[int] = []
        while heap and len(out) < k:
            _, u = heapq.heappop(heap)
            out.append(u)
            for v in self.indices[self.indptr[u]:self.indptr[u + 1]]:
                v = int(v)
                if v not in seen:
                    seen.add(v)
                    heapq.heappush(heap, (float(np.sum((self.p[v] - q) ** 2)), v))
        return np.asarray(out, np.int64)


def greedy_nearest(points: np.ndarray, edges: np.ndarray, queries: np.ndarray,
                   start: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Nearest unit of each query by greedy walk from ``start``.

    Returns (indices (M,), units visited per query (M,)); exact on a Delaunay graph.
    """
    walker = _Walker(points, edges)
    q = np.atleast_2d(np.asarray(queries, np.float64))
    res = [walker.nearest(v, start) for v in q]
    return np.array([r[0] for r in res], np.int64), np.array([r[1] for r in res], np.int64)


def greedy_knn(points: np.ndarray, edges: np.ndarray, queries: np.ndarray, k: int,
               start: int = 0) -> np.ndarray:
    """The ``k`` nearest units of each query, nearest first, shape (M, k) (fewer
    columns if the walk's component has fewer units); exact on a Delaunay graph."""
    walker = _Walker(points, edges)
    q = np.atleast_2d(np.asarray(queries, np.float64))
    rows = [walker.knn(v, k, start) for v in q]
    width = min(len(r) for r in rows) if rows else 0
    return np.stack([r[:width] for r in rows]) if rows else np.zeros((0, k), np.int64)
