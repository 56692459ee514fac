"""Best-matching-unit search, batched over samples (Schulten & Zeller eq. [1]).

For each sample v the winner is s = argmin_i ||v - w_i|| (ties: the lowest
index, as numpy.argmin), with the periodic distance on periodic dimensions.
The second winner is returned as well: the topographic error and the
competitive Hebbian rule both need it.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache
from typing import Callable, Sequence

import numpy as np
import taichi as ti

from ..backend import ensure_init
from .blocks import make_blocks
from .geometry import normalise_periods


def make_bmu2_kernel(dim: int, dist: Callable) -> Callable:
    """The kernel ``bmu2(w, x, first, second, best)``: for each row v of x (parallel over
    rows) the winner and second winner under ``dist(v, w, i)`` (a Taichi function of
    (vector, weights, row); ties keep the lower index) and the winner's ``dist``."""

    @ti.kernel
    def bmu2(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
             x: ti.types.ndarray(dtype=ti.f32, ndim=2),
             first: ti.types.ndarray(dtype=ti.i32, ndim=1),
             second: ti.types.ndarray(dtype=ti.i32, ndim=1),
             best: ti.types.ndarray(dtype=ti.f32, ndim=1)):
        n = w.shape[0]
        for m in range(x.shape[0]):  # parallel over samples
            v = ti.Vector([x[m, k] for k in ti.static(range(dim))])
            b1 = ti.math.inf
            b2 = ti.math.inf
            i1 = 0
            i2 = 0
            for i in range(n):
                d = dist(v, w, i)
                if d < b1:
                    b2 = b1
                    i2 = i1
                    b1 = d
                    i1 = i
                elif d < b2:
                    b2 = d
                    i2 = i
            first[m] = i1
            second[m] = i2
            best[m] = b1

    return bmu2


@lru_cache(maxsize=None)
def _bmu_kernel(dim: int, periods: tuple[float, ...]):
    return make_bmu2_kernel(dim, make_blocks(periods).sq_dist)


def find_bmus(weights: np.ndarray, samples: np.ndarray,
              periods: Sequence[float | None] | None = None,
              arch: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Winner, second winner and squared winner distance for each sample.

    Parameters
    ----------
    weights : (N, D) array of prototypes w_i.
    samples : (M, D) array of stimuli v.
    periods : per-dimension period, None (or 0) for a non-periodic dimension.

    Returns
    -------
    first, second : (M,) int arrays of unit indices (first == second when N == 1).
    dist2 : (M,) float32 array of ||v - w_first||^2.
    """
    ensure_init(arch)
    w = np.ascontiguousarray(weights, dtype=np.float32)
    x = np.ascontiguousarray(samples, dtype=np.float32)
    if w.ndim != 2 or x.ndim != 2 or w.shape[1] != x.shape[1]:
        raise ValueError(f"weights (N, D) and samples (M, D) must agree in D; got {w.shape} and {x.shape}")
    per = normalise_periods(periods, w.shape[1])
    m = x.shape[0]
    first = np.zeros(m, np.int32)
    second = np.zeros(m, np.int32)
    dist2 = np.zeros(m, np.float32)
    if m:
        _bmu_kernel(w.shape[1], per)(w, x, first, second, dist2)
    if w.shape[0] == 1:
        second[:] = 0
    return first, second, dist2


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(_bmu_kernel.cache_clear)
