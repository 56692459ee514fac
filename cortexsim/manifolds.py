"""Data manifolds of Schulten & Zeller's Figs. 2 and 3, as stimulus sources.

``HeterogeneousManifold`` (Fig. 3): in R^3, a 3-D box, a 2-D rectangle, a
1-D line and a circle, well apart, sampled uniformly within each part with
fixed part probabilities.

``MouseRoom`` (Fig. 2): a square room with rectangular obstacles explored by
a random walk (the "computer mouse"); it knows the exact free-space geometry,
so planned paths can be checked (no obstacle crossed) and compared with the
true shortest path (the visibility graph of the obstacle corners).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra


@dataclass(frozen=True)
class HeterogeneousManifold:
    """Box, rectangle, line and circle in R^3 (the manifold M of Schulten & Zeller's Fig. 3).

    Parts (in this order, labels 0..3): the box [0,1]^3; the rectangle
    [1.6, 2.8] x [0, 1] x {0.5}; the line from (3.4, .5, .5) to (4.6, .5, .5);
    the circle of radius 0.5 round (5.6, .5, .5) in the plane x = 5.6.
    The gaps between parts (0.6, 0.6 and 1.1) exceed the unit spacing, so no
    induced Delaunay edge joins two parts.
    """

    weights: tuple[float, float, float, float] = (0.45, 0.30, 0.10, 0.15)
    dim: int = 3
    periods: None = None
    part_names: tuple[str, ...] = ("box", "rectangle", "line", "circle")

    BOX = ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    RECT = ((1.6, 0.0), (2.8, 1.0), 0.5)          # x range, y range, z
    LINE = ((3.4, 0.5, 0.5), (4.6, 0.5, 0.5))
    CIRCLE = ((5.6, 0.5, 0.5), 0.5)

    def sample_with_labels(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """n points and their part labels."""
        p = np.asarray(self.weights, np.float64)
        labels = rng.choice(4, size=n, p=p / p.sum())
        u = rng.random((n, 3))
        out = np.empty((n, 3))
        m = labels == 0
        out[m] = u[m]
        m = labels == 1
        (x0, y0), (x1, y1), z = self.RECT[0], self.RECT[1], self.RECT[2]
        out[m] = np.stack([x0 + (x1 - x0) * u[m, 0], y0 + (y1 - y0) * u[m, 1], np.full(m.sum(), z)], 1)
        m = labels == 2
        a, b = np.asarray(self.LINE[0]), np.asarray(self.LINE[1])
        out[m] = a + u[m, :1] * (b - a)
        m = labels == 3
        c, r = np.asarray(self.CIRCLE[0]), self.CIRCLE[1]
        phi = 2 * np.pi * u[m, 0]
        out[m] = c + r * np.stack([np.zeros_like(phi), np.cos(phi), np.sin(phi)], 1)
        return out.astype(np.float32), labels

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.sample_with_labels(n, rng)[0]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([0.0, 0.0, 0.0], np.float32), np.array([6.1, 1.0, 1.0], np.float32)

    def part_distances(self, points: np.ndarray) -> np.ndarray:
        """(M, 4) distances of points to each part."""
        p = np.asarray(points, np.float64)
        lo, hi = np.asarray(self.BOX[0]), np.asarray(self.BOX[1])
        d_box = np.linalg.norm(p - np.clip(p, lo, hi), axis=1)
        (x0, y0), (x1, y1), z = self.RECT
        q = np.stack([np.clip(p[:, 0], x0, x1), np.clip(p[:, 1], y0, y1), np.full(len(p), z)], 1)
        d_rect = np.linalg.norm(p - q, axis=1)
        a, b = np.asarray(self.LINE[0]), np.asarray(self.LINE[1])
        s = np.clip((p - a) @ (b - a) / np.dot(b - a, b - a), 0, 1)
        d_line = np.linalg.norm(p - (a + s[:, None] * (b - a)), axis=1)
        c, r = np.asarray(self.CIRCLE[0]), self.CIRCLE[1]
        rel = p - c
        radial = np.hypot(rel[:, 1], rel[:, 2])
        d_circle = np.hypot(rel[:, 0], radial - r)
        return np.stack([d_box, d_rect, d_line, d_circle], 1)

    def part_of(self, points: np.ndarray) -> np.ndarray:
        """Label (0..3) of the nearest part of each point."""
        return np.argmin(self.part_distances(points), axis=1)


def _segment_hits_box(a: np.ndarray, b: np.ndarray, box: np.ndarray, shrink: float = 1e-9) -> bool:
    """Whether segment a-b meets the open rectangle box = (x0, y0, x1, y1) (Liang-Barsky)."""
    lo = box[:2] + shrink
    hi = box[2:] - shrink
    d = b - a
    t0, t1 = 0.0, 1.0
    for k in range(2):
        if abs(d[k]) < 1e-15:
            if a[k] <= lo[k] or a[k] >= hi[k]:
                return False
            continue
        ta, tb = (lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]
        if ta > tb:
            ta, tb = tb, ta
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 >= t1:
            return False
    return True


@dataclass(frozen=True)
class MouseRoom:
    """The unit-square room of Schulten & Zeller's Fig. 2 with rectangular obstacles (x0, y0, x1, y1).

    Obstacles that touch a wall reach past it, so no path can squeeze between
    them and the wall.
    """

    obstacles: tuple[tuple[float, float, float, float], ...] = (
        (0.18, -0.10, 0.30, 0.62),
        (0.45, 0.38, 0.57, 1.10),
        (0.70, -0.10, 0.82, 0.55),
        (0.70, 0.72, 1.10, 0.82),
    )
    size: float = 1.0
    dim: int = 2
    periods: None = None
    _boxes: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_boxes", np.asarray(self.obstacles, np.float64).reshape(-1, 4))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(2, np.float32), np.full(2, self.size, np.float32)

    def is_free(self, points: np.ndarray) -> np.ndarray:
        """Inside the room and outside every obstacle (closed obstacles)."""
        p = np.atleast_2d(np.asarray(points, np.float64))
        ok = np.all((p >= 0) & (p <= self.size), axis=1)
        for x0, y0, x1, y1 in self._boxes:
            ok &= ~((p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1))
        return ok

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n points uniform over the free space (rejection sampling)."""
        out = np.empty((0, 2))
        while len(out) < n:
            p = rng.random((2 * n + 16, 2)) * self.size
            out = np.concatenate([out, p[self.is_free(p)]])
        return out[:n].astype(np.float32)

    def random_walk(self, n: int, rng: np.random.Generator, step: float = 0.03,
                    start=(0.05, 0.05)) -> np.ndarray:
        """n successive positions of the mouse: steps of length ``step`` in random
        directions, a step into a wall or an obstacle being redrawn.

        ``step`` must be smaller than the thinnest obstacle, so that a free
        end point means a free step.
        """
        thinnest = float(np.min(self._boxes[:, 2:] - self._boxes[:, :2]))
        if not 0 < step < thinnest:
            raise ValueError(f"step must be in (0, {thinnest}) (the thinnest obstacle), got {step}")
        boxes = [tuple(b) for b in self._boxes.tolist()]
        size = self.size
        x, y = (float(v) for v in start)
        out = np.empty((n, 2))
        k = 0
        while k < n:
            # draw directions in batches; the loop body is plain float arithmetic
            phi = rng.uniform(0.0, 2.0 * np.pi, 4096)
            for dx, dy in zip((step * np.cos(phi)).tolist(), (step * np.sin(phi)).tolist()):
                nx_, ny_ = x + dx, y + dy
                if not (0.0 <= nx_ <= size and 0.0 <= ny_ <= size):
                    continue
                if any(x0 <= nx_ <= x1 and y0 <= ny_ <= y1 for x0, y0, x1, y1 in boxes):
                    continue
                x, y = nx_, ny_
                out[k] = x, y
                k += 1
                if k == n:
                    break
        return out.astype(np.float32)

    def segment_is_free(self, a, b) -> bool:
        """Whether the segment a-b stays in the room and crosses no obstacle's interior."""
        a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
        if not (np.all((a >= 0) & (a <= self.size)) and np.all((b >= 0) & (b <= self.size))):
            return False
        return not any(_segment_hits_box(a, b, box) for box in self._boxes)

    def path_is_free(self, points: np.ndarray) -> bool:
        """Whether the polyline through ``points`` crosses no obstacle."""
        p = np.asarray(points, np.float64)
        return all(self.segment_is_free(p[k], p[k + 1]) for k in range(len(p) - 1))

    def shortest_path_length(self, a, b) -> float:
        """Exact shortest obstacle-avoiding path length from a to b.

        Shortest paths among polygonal obstacles bend only at obstacle corners,
        so Dijkstra on the visibility graph of {a, b, corners} is exact.
        """
        corners = [(x, y) for x0, y0, x1, y1 in self._boxes for x in (x0, x1) for y in (y0, y1)]
        nodes = np.asarray([a, b] + [c for c in corners if 0 <= c[0] <= self.size and 0 <= c[1] <= self.size],
                           np.float64)
        m = len(nodes)
        rows, cols, vals = [], [], []
        for i in range(m):
            for j in range(i + 1, m):
                if self.segment_is_free(nodes[i], nodes[j]):
                    d = float(np.linalg.norm(nodes[i] - nodes[j]))
                    rows += [i, j]
                    cols += [j, i]
                    vals += [max(d, 1e-300)] * 2
        g = csr_matrix((vals, (rows, cols)), shape=(m, m))
        return float(dijkstra(g, directed=False, indices=0)[1])
