"""Shortest paths through a graph of units (Dijkstra via scipy.sparse.csgraph, and A*).

Edge weights are Euclidean lengths ||w_i - w_j||.  A start or goal given as a
point (not a unit index) is joined to its nearest unit, and that leg counts in
the length: the "computer mouse" of Schulten & Zeller's Fig. 2 walks from where it is
to the unit it excites, along the graph, and from the last unit to the target.
"""

from __future__ import annotations

import heapq

import numpy as np
from scipy.sparse.csgraph import dijkstra

from .edges import to_sparse


def _as_node(units: np.ndarray, where) -> tuple[int, float]:
    """A node index and the length of the leg from ``where`` to it."""
    arr = np.asarray(where)
    if arr.ndim == 0:
        return int(arr), 0.0
    d = np.linalg.norm(units - arr.astype(np.float64)[None, :], axis=1)
    k = int(np.argmin(d))
    return k, float(d[k])


def path_length(points: np.ndarray) -> float:
    """Length of the polyline through ``points`` (M, D)."""
    p = np.asarray(points, np.float64)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def shortest_path(units: np.ndarray, edges: np.ndarray, start, goal,
                  method: str = "dijkstra") -> tuple[np.ndarray, float]:
    """The shortest path from ``start`` to ``goal`` through the graph.

    ``start``/``goal`` are unit indices or points.  Returns the unit indices
    along the path and its length (legs from/to points included); an empty
    path and ``inf`` when the goal is not reachable.  ``method``: ``"dijkstra"``
    (scipy.sparse.csgraph) or ``"astar"`` (Euclidean heuristic, the same answer).
    """
    w = np.asarray(units, np.float64)
    s, leg0 = _as_node(w, start)
    g, leg1 = _as_node(w, goal)
    if method == "astar":
        path, length = astar_path(w, edges, s, g)
    elif method == "dijkstra":
        graph = to_sparse(edges, w.shape[0], w)
        dist, pred = dijkstra(graph, directed=False, indices=s, return_predecessors=True)
        if not np.isfinite(dist[g]):
            return np.zeros(0, np.int64), float("inf")
        path = [g]
        while path[-1] != s:
            path.append(int(pred[path[-1]]))
        path, length = np.asarray(path[::-1], np.int64), float(dist[g])
    else:
        raise ValueError(f"method must be 'dijkstra' or 'astar', got {method!r}")
    if path.size == 0:
        return path, float("inf")
    return path, length + leg0 + leg1


def astar_path(units: np.ndarray, edges: np.ndarray, start: int, goal: int) -> tuple[np.ndarray, float]:
    """A* search between unit indices with the admissible heuristic ||w - w_goal||.

    Returns (path, length), or an empty path and ``inf`` if ``goal`` is unreachable.
    """
    w = np.asarray(units, np.float64)
    graph = to_sparse(edges, w.shape[0], w)
    indptr, indices, weights = graph.indptr, graph.indices, graph.data
    h = np.linalg.norm(w - w[goal], axis=1)
    best = np.full(w.shape[0], np.inf)
    parent = np.full(w.shape[0], -1, np.int64)
    best[start] = 0.0
    heap = [(h[start], start)]
    done = np.zeros(w.shape[0], bool)
    while heap:
        _, u = heapq.heappop(heap)
        if done[u]:
            continue
        if u == goal:
            break
        done[u] = True
        for k in range(indptr[u], indptr[u + 1]):
            v = indices[k]
            g = best[u] + weights[k]
            if g < best[v]:
                best[v] = g
                parent[v] = u
                heapq.heappush(heap, (g + h[v], v))
    if not np.isfinite(best[goal]):
        return np.zeros(0, np.int64), float("inf")
    path = [goal]
    while path[-1] != start:
        path.append(int(parent[path[-1]]))
    return np.asarray(path[::-1], np.int64), float(best[goal])



class SimplexCover:
    """The union of a graph's D-simplices (its triangles in the plane, tetrahedra in space).

    ``contains(X)`` tests points against every simplex at once with
    precomputed barycentric maps, fine for the N <= a few thousand of a map.
    """

    def __init__(self, units: np.ndarray, edges: np.ndarray, tol: float = 1e-9):
        from .interpolate import graph_simplices

        w = np.asarray(units, np.float64)
        d = w.shape[1]
        simp = graph_simplices(edges, w.shape[0], d + 1)[-1]
        a = np.transpose(w[simp[:, 1:]] - w[simp[:, :1]], (0, 2, 1)) if len(simp) else np.zeros((0, d, d))
        ok = np.abs(np.linalg.det(a)) > 1e-14 if len(simp) else np.zeros(0, bool)
        self._origin = w[simp[ok, 0]] if len(simp) else np.zeros((0, d))
        self._inv = np.linalg.inv(a[ok]) if ok.any() else np.zeros((0, d, d))
        corners = w[simp[ok]] if len(simp) else np.zeros((0, d + 1, d))
        self._lo, self._hi = corners.min(axis=1), corners.max(axis=1)
        self.tol = tol

    def contains(self, X: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(X, np.float64))
        # only simplices whose bounding box meets the points' bounding box can hold them
        near = np.all((self._hi >= x.min(axis=0)) & (self._lo <= x.max(axis=0)), axis=1)
        if not near.any():
            return np.zeros(len(x), bool)
        inv, origin = self._inv[near], self._origin[near]
        c = np.einsum("skd,msd->msk", inv, x[:, None, :] - origin[None])
        b_min = np.minimum(c.min(axis=2), 1.0 - c.sum(axis=2))
        return np.any(b_min >= -self.tol, axis=1)


def smooth_path(units: np.ndarray, edges: np.ndarray, polyline: np.ndarray,
                resolution: float | None = None) -> np.ndarray:
    """Shorten a path by string-pulling inside the region the graph covers.

    Returns the shortest sub-polyline of ``polyline`` (same end points, vertices
    in order) whose shortcuts lie in the union of the graph's D-simplices
    (:class:`SimplexCover`), checked at points ``resolution`` apart (default: a
    quarter of the shortest step of the path).  Only the learned map is used, never the true free space; for the
    induced Delaunay triangulation of the explored space that union lies in
    the explored space up to slivers at convex obstacle corners.
    """
    p = np.asarray(polyline, np.float64)
    if len(p) <= 2:
        return p
    cover = SimplexCover(units, edges)
    if resolution is None:
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        resolution = 0.25 * float(np.min(seg[seg > 0])) if np.any(seg > 0) else 1.0

    def covered(a: np.ndarray, b: np.ndarray) -> bool:
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / resolution)) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        return bool(np.all(cover.contains(a + t * (b - a))))

    # shortest chain of covered shortcuts between path vertices (dynamic programming
    # over the vertices in path order: consecutive vertices are always joined)
    n = len(p)
    best = np.full(n, np.inf)
    prev = np.zeros(n, np.int64)
    best[0] = 0.0
    for k in range(1, n):
        for i in range(k):
            step = float(np.linalg.norm(p[k] - p[i]))
            if best[i] + step < best[k] and (i == k - 1 or covered(p[i], p[k])):
                best[k], prev[k] = best[i] + step, i
    chain = [n - 1]
    while chain[-1] != 0:
        chain.append(int(prev[chain[-1]]))
    return p[chain[::-1]]
