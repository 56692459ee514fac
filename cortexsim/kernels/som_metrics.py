"""Input-space distances of the SOM's winner search, and the search batched over samples.

The winner of Schulten & Zeller eq. [1], s = argmin_j d(v, w_j), with d one of

    euclidean   d^2 = sum_k (v_k - w_jk)^2      (compared squared; periodic dims the short way)
    manhattan   d   = sum_k |v_k - w_jk|        (periodic dims the short way)
    cosine      d   = 1 - v.w_j / (|v| |w_j|)   (no periodic dims; a zero vector is at d = 1)

``make_metric(periods, metric)`` returns the Taichi function every kernel
compares (inlined, specialised on the choice), ``report`` turns it into the
distance itself (the square root for Euclidean).  The batched search is
:func:`cortexsim.kernels.bmu.make_bmu2_kernel` with this distance.  Ties go to the lowest index,
as numpy.argmin.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import numpy as np
import taichi as ti

from ..backend import ensure_init
from .bmu import make_bmu2_kernel
from .geometry import make_wrap_diff

METRICS = ("euclidean", "manhattan", "cosine")
TINY = 1e-30  # keeps cosine finite for a zero vector


def make_metric(periods: tuple[float, ...], metric: str):
    """``dist(v, w, i)``: the compared distance between the vector v and row i of w."""
    wrap_diff = make_wrap_diff(periods)

    @ti.func
    def dist(v: ti.template(), w: ti.template(), i: ti.i32) -> ti.f32:
        d = 0.0
        if ti.static(metric == "euclidean"):
            for k in ti.static(range(v.n)):
                e = wrap_diff(v[k], w[i, k], k)
                d += e * e
        elif ti.static(metric == "manhattan"):
            for k in ti.static(range(v.n)):
                d += ti.abs(wrap_diff(v[k], w[i, k], k))
        else:
            dot = 0.0
            nw = 0.0
            nv = 0.0
            for k in ti.static(range(v.n)):
                dot += v[k] * w[i, k]
                nw += w[i, k] * w[i, k]
                nv += v[k] * v[k]
            d = 1.0 - dot / ti.sqrt(ti.max(nv * nw, TINY))
        return d

    return dist


def report(metric: str, compared: np.ndarray) -> np.ndarray:
    """The distance from the compared value (Euclidean kernels compare squares)."""
    c = np.asarray(compared)
    return np.sqrt(np.maximum(c, 0)) if metric == "euclidean" else c


@lru_cache(maxsize=None)
def _bmu_metric_kernel(dim: int, periods: tuple[float, ...], metric: str):
    return make_bmu2_kernel(dim, make_metric(periods, metric))


def search_bmus(kernel_for, weights: np.ndarray, samples: np.ndarray, periods: tuple[float, ...],
                metric: str, arch: str | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the batched winner search ``kernel_for(dim, periods, metric)`` (a cached
    :func:`cortexsim.kernels.bmu.make_bmu2_kernel`) on checked float32 copies of the arrays:
    (winner, second winner, compared winner distance) per sample."""
    ensure_init(arch)
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {METRICS}, got {metric!r}")
    w = np.ascontiguousarray(weights, dtype=np.float32)
    x = np.ascontiguousarray(samples, dtype=np.float32)
    if w.ndim != 2 or x.ndim != 2 or w.shape[1] != x.shape[1]:
        raise ValueError(f"weights (N, D) and samples (M, D) must agree in D; got {w.shape} and {x.shape}")
    m = x.shape[0]
    first = np.zeros(m, np.int32)
    second = np.zeros(m, np.int32)
    best = np.zeros(m, np.float32)
    if m:
        kernel_for(w.shape[1], tuple(periods), metric)(w, x, first, second, best)
    if w.shape[0] == 1:
        second[:] = 0
    return first, second, best


def find_bmus_metric(weights: np.ndarray, samples: np.ndarray, periods: tuple[float, ...],
                     metric: str = "euclidean", arch: str | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Winner, second winner and the compared winner distance (squared for Euclidean) per sample.

    Parallel over samples.  For ``metric="euclidean"`` the numbers equal
    :func:`cortexsim.kernels.bmu.find_bmus`.
    """
    return search_bmus(_bmu_metric_kernel, weights, samples, periods, metric, arch)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(_bmu_metric_kernel.cache_clear)
