"""Online elastic-net update of a 2-D sheet (Durbin & Willshaw 1987;
Durbin & Mitchison 1990).

The elastic net places the prototypes w_j of the sheet's units so as to
minimise

    E = -alpha K sum_i log sum_j exp(-|v_i - w_j|^2 / 2K^2)
        + (beta/2) sum_<j,k> |w_j - w_k|^2 ,

the second sum running over nearest neighbours on the sheet: the first term
pulls the net onto the stimuli v_i, the second (the tension) keeps neighbours
close.  Its gradient descent, taken one stimulus v at a time (a stochastic
approximation of the batch rule), is

    p_j  = exp(-|v - w_j|^2 / 2K^2) / sum_k exp(-|v - w_k|^2 / 2K^2)
    dw_j = alpha * [ p_j (v - w_j) + beta K (laplacian w)_j ]

where p_j is the soft assignment of the stimulus to unit j and
(laplacian w)_j = sum_{k in nbrs(j)} (w_k - w_j) over the 4 lattice neighbours
(wrapping on a torus; only existing neighbours on a plane).  K is annealed
from K_i to K_f (the models pass K per step).  The soft assignment is computed
relative to the best match (exp(-(d_j - d_min)/2K^2)) so it never underflows
to 0/0.  The tension uses the weights *before* the step (a double buffer), as
the gradient of E at w(t-1) requires.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache
from types import SimpleNamespace
from typing import Callable

import taichi as ti

from .blocks import BLOCK, make_blocks


def make_new_weight(height: int, width: int, dim: int, torus: bool, ops: SimpleNamespace) -> Callable:
    """``new_weight(w, x, w_new, t, j, p_j, alpha, beta_k)``: unit j's step into w_new.

    Shared by the serial, parallel and two-thread kernels (:mod:`.elastic_net_two_core`).
    """
    H, W, D = height, width, dim
    wrap_diff, wrap_value = ops.wrap_diff, ops.wrap_value

    @ti.func
    def new_weight(w: ti.template(), x: ti.template(), w_new: ti.template(), t: ti.i32,
                   j: ti.i32, p_j: ti.f32, alpha: ti.f32, beta_k: ti.f32):
        """w_new_j = w_j + alpha [p_j (v - w_j) + beta K (laplacian w)_j] (module docstring)."""
        r = j // W
        c = j % W
        for k in ti.static(range(D)):
            lap = 0.0
            # 4-neighbourhood; differences taken the short way round periodic inputs
            if ti.static(torus):
                lap += wrap_diff(w[((r + 1) % H) * W + c, k], w[j, k], k)
                lap += wrap_diff(w[((r - 1 + H) % H) * W + c, k], w[j, k], k)
                lap += wrap_diff(w[r * W + (c + 1) % W, k], w[j, k], k)
                lap += wrap_diff(w[r * W + (c - 1 + W) % W, k], w[j, k], k)
            else:
                if r + 1 < H:
                    lap += wrap_diff(w[(r + 1) * W + c, k], w[j, k], k)
                if r > 0:
                    lap += wrap_diff(w[(r - 1) * W + c, k], w[j, k], k)
                if c + 1 < W:
                    lap += wrap_diff(w[r * W + c + 1, k], w[j, k], k)
                if c > 0:
                    lap += wrap_diff(w[r * W + c - 1, k], w[j, k], k)
            step = alpha * (p_j * wrap_diff(x[t, k], w[j, k], k) + beta_k * lap)
            w_new[j, k] = wrap_value(w[j, k] + step, k)

    return new_weight


class ElasticNetKernel:
    """Compiled online elastic-net kernels for one sheet structure."""

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...],
                 torus: bool, mode: str, unroll: int = 4):
        H, W, D = height, width, dim
        N = H * W
        self.height, self.width, self.dim, self.n_units = H, W, D, N
        self.periods, self.torus, self.mode, self.unroll = periods, torus, mode, unroll
        ops = make_blocks(periods)
        n_blocks = (N + BLOCK - 1) // BLOCK

        new_weight = make_new_weight(H, W, D, torus, ops)

        @ti.kernel
        def train_serial(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         w_new: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         dist: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         k_width: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         alpha: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         beta: ti.f32, t0: ti.i32, t1: ti.i32):
            ti.loop_config(serialize=True)
            for t in range(t0, t1):
                v = ops.stimulus(x, t, D)
                d_min = ti.math.inf
                for j in range(N):
                    d = ops.sq_dist(v, w, j)
                    dist[j] = d
                    d_min = ti.min(d_min, d)
                inv = -0.5 / (k_width[t] * k_width[t])
                z = 0.0
                for j in range(N):
                    z += ti.exp((dist[j] - d_min) * inv)
                for j in range(N):
                    p_j = ti.exp((dist[j] - d_min) * inv) / z
                    new_weight(w, x, w_new, t, j, p_j, alpha[t], beta * k_width[t])
                for j in range(N):
                    for k in ti.static(range(D)):
                        w[j, k] = w_new[j, k]

        U = unroll

        @ti.kernel
        def train_parallel(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           w_new: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           dist: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           k_width: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           alpha: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           part: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           totals: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           beta: ti.f32, t0: ti.i32, count: ti.i32):
            # Each step: block minima of the distances, their minimum d_min (one
            # thread), block sums of exp(-(d - d_min)/2K^2), their total z (one thread),
            # then the update of all units into w_new and the copy back.
            # totals[0] = d_min, totals[1] = z.  Steps unrolled; step u runs if u < count.
            for u in ti.static(range(U)):
                for b in range(n_blocks):  # block minima of the distances
                    if u < count:
                        v = ops.stimulus(x, t0 + u, D)
                        m = ti.math.inf
                        for j in range(b * BLOCK, ti.min(b * BLOCK + BLOCK, N)):
                            d = ops.sq_dist(v, w, j)
                            dist[j] = d
                            m = ti.min(m, d)
                        part[b] = m
                ti.loop_config(serialize=True)
                for _ in range(1):
                    m = ti.math.inf
                    for b in range(n_blocks):
                        m = ti.min(m, part[b])
                    totals[0] = m
                for b in range(n_blocks):  # block sums of the unnormalised assignments
                    if u < count:
                        inv = -0.5 / (k_width[t0 + u] * k_width[t0 + u])
                        z = 0.0
                        for j in range(b * BLOCK, ti.min(b * BLOCK + BLOCK, N)):
                            z += ti.exp((dist[j] - totals[0]) * inv)
                        part[b] = z
                ti.loop_config(serialize=True)
                for _ in range(1):
                    z = 0.0
                    for b in range(n_blocks):  # fixed order: deterministic on every backend
                        z += part[b]
                    totals[1] = z
                for j in range(N):
                    if u < count:
                        t = t0 + u
                        inv = -0.5 / (k_width[t] * k_width[t])
                        p_j = ti.exp((dist[j] - totals[0]) * inv) / totals[1]
                        new_weight(w, x, w_new, t, j, p_j, alpha[t], beta * k_width[t])
                for j in range(N):
                    if u < count:
                        for k in ti.static(range(D)):
                            w[j, k] = w_new[j, k]

        self._serial = train_serial
        self._parallel = train_parallel
        # dual mode: the same step, each of two CPU threads on half of the rows
        self._two_core = None
        if mode == "dual":
            from .elastic_net_two_core import TwoCoreElasticNetKernel  # it builds on make_new_weight above

            self._two_core = TwoCoreElasticNetKernel(H, W, D, periods, torus)
        self._w_new = ti.ndarray(ti.f32, shape=(N, D))
        self._dist = ti.ndarray(ti.f32, shape=(N,))
        self._part = ti.ndarray(ti.f32, shape=(n_blocks,))
        self._totals = ti.ndarray(ti.f32, shape=(2,))

    def train(self, w, x, k_width, alpha, beta: float, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 on the weights ``w`` (ndarray (N, D)).

        ``k_width`` and ``alpha`` are per-step arrays (the K and learning-rate
        schedules), ``beta`` the tension constant.
        """
        if t1 <= t0:
            return
        if self.mode == "serial":
            self._serial(w, self._w_new, self._dist, x, k_width, alpha, float(beta), t0, t1)
            return
        if self._two_core is not None:
            self._two_core.train(w, self._w_new, self._dist, x, k_width, alpha, beta, t0, t1)
            return
        for t in range(t0, t1, self.unroll):
            self._parallel(w, self._w_new, self._dist, x, k_width, alpha, self._part,
                           self._totals, float(beta), t, min(self.unroll, t1 - t))


@lru_cache(maxsize=32)
def make_elastic_net_kernel(height: int, width: int, dim: int, periods: tuple[float, ...],
                            torus: bool, mode: str) -> ElasticNetKernel:
    """A cached :class:`ElasticNetKernel` for this structure."""
    return ElasticNetKernel(height, width, dim, periods, torus, mode)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_elastic_net_kernel.cache_clear)
