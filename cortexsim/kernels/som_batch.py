"""Kohonen's batch SOM: one epoch = winners against fixed weights, then neighbourhood means.

Batch map (Kohonen 2001, "Self-Organizing Maps", sec. 3.14; Kohonen & Somervuo
2002): with the weights of the epoch fixed, every sample x_i gets its winner
s_i = argmin_j d(x_i, w_j) (eq. [1] of Schulten & Zeller), then every unit
becomes the neighbourhood-weighted mean

    w_j = sum_i h(||j - s_i||, sigma) x_i / sum_i h(||j - s_i||, sigma)
        = sum_k h_jk S_k / sum_k h_jk n_k,   S_k = sum_{s_i = k} x_i, n_k = #{s_i = k}

so the per-sample work is the winner search alone, and the mean is a lattice
convolution of the per-unit hit sums S_k and counts n_k (units within
truncate * sigma of j, a disc on the lattice).

* Winners: parallel over tiles of TILE samples (CPU).  A thread holds its
  tile's samples in registers and streams the (N, D) weights once per tile
  (they stay in cache), keeping one running minimum per sample: the compiler
  turns the TILE independent distance chains into SIMD lanes (measured on 2
  cores, 64 x 64 units, 5-D: 4-6x faster than one sample per thread with 8
  running minima over units).  The distances are the ordinary ones, computed
  term by term as every other winner search (no |x|^2 - 2 x.w + |w|^2
  rewriting, which loses the winner in near ties), and ties keep the lowest
  index, so the winners equal ``predict``'s.  On a GPU a thread takes one sample.
* Hit sums S_k, n_k: gathered on the host (numpy bincount, float64): no float
  atomics, so the result does not depend on thread timing.
* Means: parallel over units.  The rectangular Gaussian factorises,
  h = exp(-dx^2/2s^2) exp(-dy^2/2s^2), so it is read from one table of
  exp(-d^2/2s^2) and each row's part of the disc dx^2 + dy^2 <= (truncate s)^2
  is found once per row: no exponential and no test per pair.  Other lattices
  and neighbourhoods evaluate h per pair.  A unit whose weight sum is not
  positive (no data near it, or a Mexican hat's negative lobe dominating) keeps
  its weight.

Missing values (``missing=True``, :mod:`.som_missing`): winners by the
distance over the present components (rescaled by n / p), and per component c
its own sums S_kc = sum of the present x_ic and counts n_kc, so that
w_jc = sum_k h_jk S_kc / sum_k h_jk n_kc; a component no sample near j has keeps its value.
With no NaN in the data these are the ordinary epoch's terms (bit-identical weights in the tests).
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import numpy as np
import taichi as ti

from ..backend import current_arch, is_gpu
from .sheet_lattice import disc_half_width, make_lattice, make_neighborhood, support_radius
from .som_metrics import make_metric
from .som_missing import make_missing_metric

MIN_WEIGHT = 1e-12  # a unit whose neighbourhood weight sum is below this keeps its weight
FLOAT_INDEX_LIMIT = 2 ** 24  # unit indices held as float32 (SIMD blends) are exact below this


def tile_size(dim: int, gpu: bool) -> int:
    """Samples per thread of the winner search: one on a GPU; on the CPU enough for a SIMD
    register of float32 at low D, fewer at high D, where the tile's D x TILE numbers no
    longer fit in registers and the unrolled code compiles slowly."""
    if gpu:
        return 1
    return 8 if dim <= 16 else 4 if dim <= 64 else 1


class BatchSomKernel:
    """Compiled batch-SOM epoch for one structure (use :func:`make_batch_som_kernel`)."""

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                 lattice: str, neighborhood: str, metric: str, truncate: float, missing: bool = False):
        D, N = dim, height * width
        self.n_units, self.dim, self.missing = N, D, missing
        self.reach = support_radius(neighborhood, truncate)
        self.table_size = max(height, width) + 1
        C = D if missing else 1  # count columns: one per component when components may be missing
        self.count_columns = C
        dist = make_missing_metric(periods, metric) if missing else make_metric(periods, metric)
        sheet = make_lattice(height, width, torus, lattice)
        h_of = make_neighborhood(neighborhood)
        factorised = lattice == "rectangular" and neighborhood == "gaussian"
        self.factorised = factorised
        T = tile_size(D, is_gpu(current_arch()))
        float_index = N < FLOAT_INDEX_LIMIT
        reach = self.reach

        @ti.kernel
        def winners(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                    x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                    out: ti.types.ndarray(dtype=ti.i32, ndim=1)):
            n = x.shape[0]
            for tile in range((n + T - 1) // T):  # parallel over tiles of samples
                m0 = tile * T
                # the tile's samples (rows past the end repeat the last one), in registers
                xm = ti.Matrix([[x[ti.min(m0 + s, n - 1), k] for k in ti.static(range(D))]
                                for s in ti.static(range(T))])
                best = ti.Vector([ti.math.inf] * T)
                unit = ti.Vector([0.0 if ti.static(float_index) else 0] * T)
                for j in range(N):
                    jj = ti.cast(j, ti.f32) if ti.static(float_index) else j
                    for s in ti.static(range(T)):
                        d = dist(ti.Vector([xm[s, k] for k in ti.static(range(D))]), w, j)
                        closer = d < best[s]  # strict: ties keep the lowest index
                        best[s] = ti.select(closer, d, best[s])
                        unit[s] = ti.select(closer, jj, unit[s])
                for s in ti.static(range(T)):
                    if m0 + s < n:
                        out[m0 + s] = ti.cast(unit[s], ti.i32)

        @ti.kernel
        def smooth(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   acc: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   g: ti.types.ndarray(dtype=ti.f32, ndim=1),
                   sg: ti.f32):
            cut = reach * sg
            cut2 = cut * cut
            for j in range(N):  # parallel over units
                num = ti.Vector([0.0] * D)
                den = ti.Vector([0.0] * C)
                ylo, yhi, xlo, xhi = sheet.reach_window(j, cut)
                for dy in range(ylo, yhi):
                    if ti.static(factorised):
                        rem = cut2 - ti.cast(dy * dy, ti.f32)
                        if rem >= 0.0:
                            # the row's part of the disc: dx^2 <= rem (exact in float32 for
                            # integer offsets, so the same units as a per-pair test)
                            m = disc_half_width(rem)
                            hy = g[ti.abs(dy)]
                            for dx in range(ti.max(xlo, -m), ti.min(xhi, m + 1)):
                                k = sheet.unit_at(j, dy, dx)
                                hk = hy * g[ti.abs(dx)]
                                for c in ti.static(range(D)):
                                    num[c] += hk * acc[k, c]
                                for c in ti.static(range(C)):
                                    den[c] += hk * acc[k, D + c]
                    else:
                        for dx in range(xlo, xhi):
                            k = sheet.unit_at(j, dy, dx)
                            d2 = sheet.d2(j, k)
                            if d2 <= cut2:
                                hk = h_of(d2, sg)
                                for c in ti.static(range(D)):
                                    num[c] += hk * acc[k, c]
                                for c in ti.static(range(C)):
                                    den[c] += hk * acc[k, D + c]
                for c in ti.static(range(D)):
                    dc = den[c if ti.static(C > 1) else 0]
                    if dc > MIN_WEIGHT:
                        w[j, c] = num[c] / dc

        self._winners = winners
        self._smooth = smooth

    def winners(self, w, x_device) -> np.ndarray:
        """The winner of every row of ``x_device`` against the weights ``w`` (ties: lowest index)."""
        win = np.zeros(x_device.shape[0], np.int32)
        self._winners(w, x_device, win)
        return win

    def hit_sums(self, x: np.ndarray, win: np.ndarray) -> np.ndarray:
        """(N, D + C) float32: per unit the sums S_k of the samples it wins, then their counts n_k
        (per component, over the present values, when components may be missing)."""
        n, D = self.n_units, self.dim
        acc = np.empty((n, D + self.count_columns), np.float32)
        if self.missing:
            present = ~np.isnan(x)
            for c in range(D):
                acc[:, c] = np.bincount(win, weights=np.where(present[:, c], x[:, c], 0.0), minlength=n)
                acc[:, D + c] = np.bincount(win, weights=present[:, c].astype(np.float64), minlength=n)
        else:
            for c in range(D):
                acc[:, c] = np.bincount(win, weights=x[:, c], minlength=n)
            acc[:, D] = np.bincount(win, minlength=n)
        return acc

    def epoch(self, w, x: np.ndarray, x_device, sigma: float) -> np.ndarray:
        """One batch epoch on the weights ``w`` (Taichi (N, D)); ``x`` the samples in numpy,
        ``x_device`` the same on the device.  Returns the epoch's winners."""
        win = self.winners(w, x_device)
        d = np.arange(self.table_size, dtype=np.float64)
        g = np.exp(-0.5 * d * d / (float(sigma) ** 2)).astype(np.float32)  # exp(-d^2 / 2 sigma^2)
        self._smooth(w, self.hit_sums(x, win), g, float(sigma))
        return win


@lru_cache(maxsize=32)
def make_batch_som_kernel(height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                          lattice: str, neighborhood: str, metric: str,
                          truncate: float = 4.0, missing: bool = False) -> BatchSomKernel:
    """A cached :class:`BatchSomKernel` (compiled on first use); ``missing``: NaN-aware."""
    return BatchSomKernel(height, width, dim, periods, torus, lattice, neighborhood, metric, float(truncate),
                          bool(missing))


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_batch_som_kernel.cache_clear)
