"""Online Kohonen update of a 2-D sheet (seed eqs. [7]-[10]).

For stimulus v(t) with winner s (eq. [1]), every unit j of the H x W sheet moves

    w_j(t) = w_j(t-1) + eps(t) * h_js(t) * (v(t) - w_j(t-1))            [7]
    h_js   = exp(-||j - s||^2 / (2 sigma(t)^2))                          [9]

where ||j - s|| is the distance on the lattice: the minimum-image distance
on a torus (periodic sheet, the cortical default), the plain one on an open
plane.  Along periodic *input* dimensions (the retina's x, y on the torus)
both the winner's distance and the update direction v - w take the shortest
way round, and w is wrapped back into [0, period).

Truncation: units with ||j - s|| > truncate * sigma are left unchanged; with
the default truncate = 4 the largest neglected h is exp(-8) = 3.4e-4 of the
winner's update.

The schedules eps(t), sigma(t) (eqs. [8], [10]) are computed by the models and
passed in as per-step arrays, so a kernel never needs to know them.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import math
from functools import lru_cache

import taichi as ti

BLOCK = 64  # units scanned by one thread in a level of the parallel arg-min
LANES = 8   # independent running minima in the serial winner search


def _levels(n: int) -> list[int]:
    """Sizes of the successive partial-minimum arrays of the blocked arg-min."""
    sizes = []
    while n > BLOCK:
        n = (n + BLOCK - 1) // BLOCK
        sizes.append(n)
    return sizes


class SomKernel:
    """Compiled online-SOM training kernels for one sheet structure.

    Use :func:`make_som_kernel`, which caches instances.
    """

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...],
                 torus: bool, mode: str, truncate: float, unroll: int = 8,
                 n_match: int | None = None):
        from .geometry import make_wrap_diff, make_wrap_value

        self.height, self.width, self.dim = height, width, dim
        self.periods, self.torus, self.mode = periods, torus, mode
        self.truncate = float(truncate)
        self.unroll = unroll
        self.n_units = height * width
        H, W, D, N = height, width, dim, self.n_units
        M = dim if n_match is None else n_match  # leading dims that take part in the winner search
        self.n_match = M
        trunc = self.truncate
        wrap_diff = make_wrap_diff(periods)
        wrap_value = make_wrap_value(periods)

        @ti.func
        def update_unit(w: ti.template(), x: ti.template(), t: ti.i32, j: ti.i32,
                        coeff: ti.f32):
            for k in ti.static(range(D)):
                w[j, k] = wrap_value(w[j, k] + coeff * wrap_diff(x[t, k], w[j, k], k), k)

        @ti.func
        def scan_min(w: ti.template(), x: ti.template(), t: ti.i32, lo: ti.i32, hi: ti.i32):
            best = ti.math.inf
            bi = lo
            for i in range(lo, hi):
                d = 0.0
                for k in ti.static(range(M)):
                    e = wrap_diff(x[t, k], w[i, k], k)
                    d += e * e
                if d < best:
                    best = d
                    bi = i
            return best, bi

        @ti.func
        def window(c: ti.i32, r: ti.i32, size: ti.i32):
            """Lattice offsets [lo, hi) around coordinate c along an axis of ``size``."""
            lo = -r
            hi = r + 1
            if ti.static(torus):
                if 2 * r + 1 >= size:  # the window wraps onto itself: take each unit once
                    lo = -(size // 2)
                    hi = lo + size
            else:
                lo = ti.max(-r, -c)
                hi = ti.min(r, size - 1 - c) + 1
            return lo, hi

        @ti.kernel
        def train_serial(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         hrow: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         hcol: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         colidx: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         t0: ti.i32, t1: ti.i32):
            ti.loop_config(serialize=True)
            for t in range(t0, t1):
                # Winner search with LANES independent (best, index) pairs, unit
                # i going to lane i % LANES: the compare-and-keep chains no longer
                # wait on each other, and the stimulus sits in registers.
                # Measured 2x faster than one running minimum (65,536 5-D units).
                xv = ti.Vector([x[t, k] for k in ti.static(range(M))])
                bv = ti.Vector([ti.math.inf] * LANES)
                bi = ti.Vector([0] * LANES)
                for ii in range(N // LANES):
                    for u in ti.static(range(LANES)):
                        i = ii * LANES + u
                        d = 0.0
                        for k in ti.static(range(M)):
                            e = wrap_diff(xv[k], w[i, k], k)
                            d += e * e
                        if d < bv[u]:
                            bv[u] = d
                            bi[u] = i
                for i in range(N - N % LANES, N):  # the tail, into lane 0
                    d = 0.0
                    for k in ti.static(range(M)):
                        e = wrap_diff(xv[k], w[i, k], k)
                        d += e * e
                    if d < bv[0]:
                        bv[0] = d
                        bi[0] = i
                # merge the lanes; equal distances keep the lower index (numpy.argmin)
                best = bv[0]
                s = bi[0]
                for u in ti.static(range(1, LANES)):
                    if bv[u] < best or (bv[u] == best and bi[u] < s):
                        best = bv[u]
                        s = bi[u]
                winners[t] = s
                sg = sigma[t]
                cut2 = (trunc * sg) * (trunc * sg)
                r = ti.cast(ti.floor(trunc * sg), ti.i32)
                inv = -0.5 / (sg * sg)
                sy = s // W
                sx = s % W
                ylo, yhi = window(sy, r, H)
                xlo, xhi = window(sx, r, W)
                # the Gaussian of eq. [9] factorises: exp(-(dx^2+dy^2)/2s^2) =
                # exp(-dx^2/2s^2) exp(-dy^2/2s^2): (H + W) exps instead of H * W.
                # Column indices (wrapped on a torus) are tabulated once per step so
                # that the inner loop has no branch and no modulo.
                for dy in range(ylo, yhi):
                    hrow[dy - ylo] = ti.exp(ti.cast(dy * dy, ti.f32) * inv)
                for dx in range(xlo, xhi):
                    xx = sx + dx
                    if ti.static(torus):
                        xx = (xx + W) % W
                    colidx[dx - xlo] = xx
                    hcol[dx - xlo] = eps[t] * ti.exp(ti.cast(dx * dx, ti.f32) * inv)
                for dy in range(ylo, yhi):
                    rem = cut2 - ti.cast(dy * dy, ti.f32)
                    if rem >= 0.0:
                        # the row's part of the disc dx^2 + dy^2 <= (truncate*sigma)^2
                        m = ti.cast(ti.floor(ti.sqrt(rem)), ti.i32)
                        if ti.cast((m + 1) * (m + 1), ti.f32) <= rem:
                            m += 1
                        if ti.cast(m * m, ti.f32) > rem:
                            m -= 1
                        yy = sy + dy
                        if ti.static(torus):
                            yy = (yy + H) % H
                        base = yy * W
                        hy = hrow[dy - ylo]
                        for dx in range(ti.max(xlo, -m), ti.min(xhi, m + 1)):
                            c = dx - xlo
                            update_unit(w, x, t, base + colidx[c], hy * hcol[c])

        levels = _levels(N)
        self._scratch_sizes = levels
        U = unroll

        @ti.func
        def lattice_d2(j: ti.i32, s: ti.i32) -> ti.f32:
            dy = ti.abs(j // W - s // W)
            dx = ti.abs(j % W - s % W)
            if ti.static(torus):
                dy = ti.min(dy, H - dy)
                dx = ti.min(dx, W - dx)
            return ti.cast(dx * dx + dy * dy, ti.f32)

        nlev = len(levels)

        @ti.kernel
        def train_parallel(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                           vals: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           idx: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           t0: ti.i32, count: ti.i32):
            for u in ti.static(range(U)):
                # level 0: each thread scans BLOCK units of the sheet
                if ti.static(nlev > 0):
                    for b in range(levels[0]):
                        if u < count:
                            lo = b * BLOCK
                            best, bi = scan_min(w, x, t0 + u, lo, ti.min(lo + BLOCK, N))
                            vals[0, b] = best
                            idx[0, b] = bi
                # further levels: reduce BLOCK partial minima per thread
                for lv in ti.static(range(1, nlev)):
                    for b in range(levels[lv]):
                        if u < count:
                            lo = b * BLOCK
                            hi = ti.min(lo + BLOCK, levels[lv - 1])
                            best = ti.math.inf
                            bi = 0
                            for i in range(lo, hi):
                                if vals[lv - 1, i] < best:  # strict: ties keep the lower index
                                    best = vals[lv - 1, i]
                                    bi = idx[lv - 1, i]
                            vals[lv, b] = best
                            idx[lv, b] = bi
                ti.loop_config(serialize=True)
                for _ in range(1):
                    if u < count:
                        t = t0 + u
                        s = 0
                        if ti.static(nlev == 0):
                            best0, s = scan_min(w, x, t, 0, N)
                        else:
                            best = ti.math.inf
                            for i in range(levels[nlev - 1]):
                                if vals[nlev - 1, i] < best:
                                    best = vals[nlev - 1, i]
                                    s = idx[nlev - 1, i]
                        winners[t] = s
                for j in range(N):
                    if u < count:
                        t = t0 + u
                        s = winners[t]
                        sg = sigma[t]
                        d2 = lattice_d2(j, s)
                        if d2 <= (trunc * sg) * (trunc * sg):
                            update_unit(w, x, t, j, eps[t] * ti.exp(-0.5 * d2 / (sg * sg)))

        self._train_serial = train_serial
        self._train_parallel = train_parallel
        self._vals = None
        self._idx = None
        self._hrow = None

    def train(self, w, x, sigma, eps, winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 on the weights ``w`` (Taichi ndarray (N, D)).

        ``x`` (T, D), ``sigma`` (T,), ``eps`` (T,) and ``winners`` (T,) are
        Taichi ndarrays (or numpy arrays) indexed by step; the winners of the
        steps are written to ``winners``.
        """
        if t1 <= t0:
            return
        if self.mode == "serial":
            if self._hrow is None:
                self._hrow = ti.ndarray(ti.f32, shape=(self.height + 1,))
                self._hcol = ti.ndarray(ti.f32, shape=(self.width + 1,))
                self._colidx = ti.ndarray(ti.i32, shape=(self.width + 1,))
            self._train_serial(w, x, sigma, eps, winners, self._hrow, self._hcol,
                               self._colidx, t0, t1)
            return
        if self._vals is None:
            width = max(self._scratch_sizes) if self._scratch_sizes else 1
            nl = max(len(self._scratch_sizes), 1)
            self._vals = ti.ndarray(ti.f32, shape=(nl, width))
            self._idx = ti.ndarray(ti.i32, shape=(nl, width))
        for t in range(t0, t1, self.unroll):
            self._train_parallel(w, x, sigma, eps, winners, self._vals, self._idx,
                                 t, min(self.unroll, t1 - t))


@lru_cache(maxsize=64)
def make_som_kernel(height: int, width: int, dim: int, periods: tuple[float, ...],
                    torus: bool, mode: str, truncate: float = 4.0,
                    n_match: int | None = None) -> SomKernel:
    """A cached :class:`SomKernel` for this structure (compiled on first use).

    ``n_match``: only the first n_match dimensions choose the winner; the
    others (e.g. the motor vector V_j of seed eq. [6]) are output dimensions,
    learned by the same rule [7] but not matched.  None: all dimensions.
    """
    if n_match is not None and not 1 <= n_match <= dim:
        raise ValueError(f"n_match must be in 1..{dim}, got {n_match}")
    if height < 1 or width < 1:
        raise ValueError("sheet height and width must be >= 1")
    if not math.isfinite(truncate) or truncate <= 0:
        raise ValueError("truncate must be > 0")
    return SomKernel(height, width, dim, periods, torus, mode, truncate, n_match=n_match)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_som_kernel.cache_clear)
