"""Kohonen's batch SOM: one epoch = winners against fixed weights, then neighbourhood means.

Batch map (Kohonen 2001, "Self-Organizing Maps", sec. 3.14; Kohonen & Somervuo
2002): with the weights of the epoch fixed, every sample x_i gets its winner
s_i = argmin_j d(x_i, w_j) (eq. [1] of Schulten & Zeller), then every unit
becomes the neighbourhood-weighted mean

    w_j = sum_i h(||j - s_i||, sigma) x_i / sum_i h(||j - s_i||, sigma)
        = sum_k h_jk S_k / sum_k h_jk n_k,   S_k = sum_{s_i = k} x_i, n_k = #{s_i = k}

The winner search runs in parallel over samples; the per-unit sums S_k, n_k
are gathered deterministically on the host (numpy bincount: no float atomics,
so the result does not depend on thread timing); the means run in parallel
over units, each summing over the units within the neighbourhood's reach.
A unit whose weight sum is not positive (no data near it, or a Mexican hat's
negative lobe dominating) keeps its weight.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import numpy as np
import taichi as ti

from .blocks import make_blocks, make_scan_argmin
from .sheet_lattice import make_lattice, make_neighborhood, support_radius
from .som_metrics import make_metric

MIN_WEIGHT = 1e-12  # a unit whose neighbourhood weight sum is below this keeps its weight


class BatchSomKernel:
    """Compiled batch-SOM epoch for one structure (use :func:`make_batch_som_kernel`)."""

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                 lattice: str, neighborhood: str, metric: str, truncate: float):
        D, N = dim, height * width
        self.n_units, self.dim = N, D
        ops = make_blocks(periods)
        nearest = make_scan_argmin(make_metric(periods, metric))
        sheet = make_lattice(height, width, torus, lattice)
        h_of = make_neighborhood(neighborhood)
        reach = support_radius(neighborhood, truncate)
        # 8 running minima (unit i in lane i % 8) speed the scan of low-D inputs; at large D
        # their unrolled code (8 x D) compiles slowly, and the samples give parallelism anyway
        lanes = metric == "euclidean" and dim <= 16

        @ti.kernel
        def winners(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                    x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                    out: ti.types.ndarray(dtype=ti.i32, ndim=1)):
            for m in range(x.shape[0]):  # parallel over samples
                v = ops.stimulus(x, m, D)
                s = 0
                if ti.static(lanes):
                    s = ops.nearest_unit(w, v, N)  # 8 running minima, lowest index on ties
                else:
                    best, s = nearest(w, v, 0, N)
                out[m] = s

        @ti.kernel
        def smooth(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   sums: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   counts: ti.types.ndarray(dtype=ti.f32, ndim=1),
                   sg: ti.f32):
            cut = reach * sg
            for j in range(N):  # parallel over units
                num = ti.Vector([0.0] * D)
                den = 0.0
                ylo, yhi, xlo, xhi = sheet.reach_window(j, cut)
                for dy in range(ylo, yhi):
                    for dx in range(xlo, xhi):
                        k = sheet.unit_at(j, dy, dx)
                        if counts[k] > 0.0:
                            d2 = sheet.d2(j, k)
                            if d2 <= cut * cut:
                                hk = h_of(d2, sg)
                                den += hk * counts[k]
                                for c in ti.static(range(D)):
                                    num[c] += hk * sums[k, c]
                if den > MIN_WEIGHT:
                    for c in ti.static(range(D)):
                        w[j, c] = num[c] / den

        self._winners = winners
        self._smooth = smooth

    def epoch(self, w, x: np.ndarray, x_device, sigma: float) -> np.ndarray:
        """One batch epoch on the weights ``w`` (Taichi (N, D)); ``x`` the samples in numpy,
        ``x_device`` the same on the device.  Returns the epoch's winners."""
        m = x.shape[0]
        win = np.zeros(m, np.int32)
        self._winners(w, x_device, win)
        counts = np.bincount(win, minlength=self.n_units).astype(np.float32)
        sums = np.empty((self.n_units, self.dim), np.float32)
        for c in range(self.dim):
            sums[:, c] = np.bincount(win, weights=x[:, c], minlength=self.n_units)
        self._smooth(w, sums, counts, float(sigma))
        return win


@lru_cache(maxsize=32)
def make_batch_som_kernel(height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                          lattice: str, neighborhood: str, metric: str,
                          truncate: float = 4.0) -> BatchSomKernel:
    """A cached :class:`BatchSomKernel` (compiled on first use)."""
    return BatchSomKernel(height, width, dim, periods, torus, lattice, neighborhood, metric, float(truncate))


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_batch_som_kernel.cache_clear)
