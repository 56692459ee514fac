"""Online elastic-net update of a 2-D sheet (Durbin & Willshaw 1987;
Durbin & Mitchison 1990).

The elastic net minimises
    E = -alpha K sum_i log sum_j exp(-|v_i - y_j|^2 / 2K^2)
        + (beta/2) sum_<j,k> |y_j - y_k|^2 ,
the second sum running over nearest neighbours on the sheet.  Its gradient
descent, taken one stimulus v at a time (a stochastic approximation of the
batch rule), is

    w_j  = exp(-|v - y_j|^2 / 2K^2) / sum_k exp(-|v - y_k|^2 / 2K^2)
    dy_j = alpha * [ w_j (v - y_j) + beta K (laplacian y)_j ]

with (laplacian y)_j = sum_{k in nbrs(j)} (y_k - y_j) over the 4 lattice
neighbours (wrapping on a torus; only existing neighbours on a plane).  K is
annealed from K_i to K_f (the models pass K per step).  The soft assignment is
computed relative to the best match (exp(-(d_j - d_min)/2K^2)) so it never
underflows to 0/0.  The tension uses the weights *before* the step (a double
buffer), as the gradient of E at y(t-1) requires.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import taichi as ti

BLOCK = 64


class ElasticNetKernel:
    """Compiled online elastic-net kernels for one sheet structure."""

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...],
                 torus: bool, mode: str, unroll: int = 4):
        from .geometry import make_wrap_diff, make_wrap_value

        H, W, D = height, width, dim
        N = H * W
        self.height, self.width, self.dim, self.n_units = H, W, D, N
        self.periods, self.torus, self.mode, self.unroll = periods, torus, mode, unroll
        wrap_diff = make_wrap_diff(periods)
        wrap_value = make_wrap_value(periods)
        nblocks = (N + BLOCK - 1) // BLOCK

        @ti.func
        def dist2(y: ti.template(), x: ti.template(), t: ti.i32, j: ti.i32) -> ti.f32:
            d = 0.0
            for k in ti.static(range(D)):
                e = wrap_diff(x[t, k], y[j, k], k)
                d += e * e
            return d

        @ti.func
        def new_value(y: ti.template(), x: ti.template(), buf: ti.template(), t: ti.i32,
                      j: ti.i32, wj: ti.f32, alpha: ti.f32, beta_k: ti.f32):
            r = j // W
            c = j % W
            for k in ti.static(range(D)):
                lap = 0.0
                # 4-neighbourhood; differences taken the short way round periodic inputs
                if ti.static(torus):
                    lap += wrap_diff(y[((r + 1) % H) * W + c, k], y[j, k], k)
                    lap += wrap_diff(y[((r - 1 + H) % H) * W + c, k], y[j, k], k)
                    lap += wrap_diff(y[r * W + (c + 1) % W, k], y[j, k], k)
                    lap += wrap_diff(y[r * W + (c - 1 + W) % W, k], y[j, k], k)
                else:
                    if r + 1 < H:
                        lap += wrap_diff(y[(r + 1) * W + c, k], y[j, k], k)
                    if r > 0:
                        lap += wrap_diff(y[(r - 1) * W + c, k], y[j, k], k)
                    if c + 1 < W:
                        lap += wrap_diff(y[r * W + c + 1, k], y[j, k], k)
                    if c > 0:
                        lap += wrap_diff(y[r * W + c - 1, k], y[j, k], k)
                step = alpha * (wj * wrap_diff(x[t, k], y[j, k], k) + beta_k * lap)
                buf[j, k] = wrap_value(y[j, k] + step, k)

        @ti.kernel
        def train_serial(y: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         buf: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         dist: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         kk: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         alpha: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         beta: ti.f32, t0: ti.i32, t1: ti.i32):
            ti.loop_config(serialize=True)
            for t in range(t0, t1):
                dmin = ti.math.inf
                for j in range(N):
                    d = dist2(y, x, t, j)
                    dist[j] = d
                    dmin = ti.min(dmin, d)
                inv = -0.5 / (kk[t] * kk[t])
                z = 0.0
                for j in range(N):
                    z += ti.exp((dist[j] - dmin) * inv)
                for j in range(N):
                    wj = ti.exp((dist[j] - dmin) * inv) / z
                    new_value(y, x, buf, t, j, wj, alpha[t], beta * kk[t])
                for j in range(N):
                    for k in ti.static(range(D)):
                        y[j, k] = buf[j, k]

        U = unroll

        @ti.kernel
        def train_parallel(y: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           buf: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           dist: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           kk: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           alpha: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           part: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           scal: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           beta: ti.f32, t0: ti.i32, count: ti.i32):
            for u in ti.static(range(U)):
                for b in range(nblocks):  # block minima of the distances
                    if u < count:
                        m = ti.math.inf
                        for j in range(b * BLOCK, ti.min(b * BLOCK + BLOCK, N)):
                            d = dist2(y, x, t0 + u, j)
                            dist[j] = d
                            m = ti.min(m, d)
                        part[b] = m
                ti.loop_config(serialize=True)
                for _ in range(1):
                    m = ti.math.inf
                    for b in range(nblocks):
                        m = ti.min(m, part[b])
                    scal[0] = m
                for b in range(nblocks):  # block sums of the unnormalised assignments
                    if u < count:
                        inv = -0.5 / (kk[t0 + u] * kk[t0 + u])
                        z = 0.0
                        for j in range(b * BLOCK, ti.min(b * BLOCK + BLOCK, N)):
                            z += ti.exp((dist[j] - scal[0]) * inv)
                        part[b] = z
                ti.loop_config(serialize=True)
                for _ in range(1):
                    z = 0.0
                    for b in range(nblocks):  # fixed order: deterministic on every backend
                        z += part[b]
                    scal[1] = z
                for j in range(N):
                    if u < count:
                        t = t0 + u
                        inv = -0.5 / (kk[t] * kk[t])
                        wj = ti.exp((dist[j] - scal[0]) * inv) / scal[1]
                        new_value(y, x, buf, t, j, wj, alpha[t], beta * kk[t])
                for j in range(N):
                    if u < count:
                        for k in ti.static(range(D)):
                            y[j, k] = buf[j, k]

        self._serial = train_serial
        self._parallel = train_parallel
        self._buf = ti.ndarray(ti.f32, shape=(N, D))
        self._dist = ti.ndarray(ti.f32, shape=(N,))
        self._part = ti.ndarray(ti.f32, shape=(nblocks,))
        self._scal = ti.ndarray(ti.f32, shape=(2,))

    def train(self, y, x, k_width, alpha, beta: float, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 on weights ``y`` (ndarray (N, D)).

        ``k_width`` and ``alpha`` are per-step arrays (the K and learning-rate
        schedules), ``beta`` the tension constant.
        """
        if t1 <= t0:
            return
        if self.mode == "serial":
            self._serial(y, self._buf, self._dist, x, k_width, alpha, float(beta), t0, t1)
            return
        for t in range(t0, t1, self.unroll):
            self._parallel(y, self._buf, self._dist, x, k_width, alpha, self._part, self._scal,
                           float(beta), t, min(self.unroll, t1 - t))


@lru_cache(maxsize=32)
def make_elastic_net_kernel(height: int, width: int, dim: int, periods: tuple[float, ...],
                            torus: bool, mode: str) -> ElasticNetKernel:
    """A cached :class:`ElasticNetKernel` for this structure."""
    return ElasticNetKernel(height, width, dim, periods, torus, mode)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_elastic_net_kernel.cache_clear)
