"""Missing values (NaN) in the SOM: distances over the present components, updates of those only.

A component v_k that is NaN is *missing*; the others are present (P = the
present ones among the n compared dimensions, p = |P| >= 1).  As in intrasom
(and SOM Toolbox's ``som_bmus``), the winner of Schulten & Zeller eq. [1] is
chosen on the present components alone, rescaled so that samples missing
different numbers of components are compared on one scale:

    euclidean   d^2 = (n / p) sum_{k in P} (v_k - w_jk)^2
    manhattan   d   = (n / p) sum_{k in P} |v_k - w_jk|
    cosine      d   = 1 - sum_P v_k w_jk / sqrt(sum_P v_k^2 sum_P w_jk^2)   (scale-free: no factor)

and the online update (eq. [7]) moves only the present components,
w_jk += c (v_k - w_jk) for k in P; absent ones keep their value exactly.
With no component missing, n / p = 1 and the terms are the ordinary kernels'
(:mod:`.som_metrics`, :mod:`.blocks`); the compiler may still add them in
another order (the query search's distances then differ in the last bit; the
online and batch weights came out bit-identical in tests/test_som_missing.py),
so the models run the ordinary kernels on chunks of data without NaN.

A NaN is told by its bits (exponent all ones, mantissa not zero), not by
``x != x``, which fast-math compilation may fold away.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache
from types import SimpleNamespace

import numpy as np
import taichi as ti

from .bmu import make_bmu2_kernel
from .blocks import make_blocks
from .geometry import make_wrap_diff
from .som_metrics import TINY, search_bmus

ABS_MASK = 0x7FFFFFFF
INF_BITS = 0x7F800000  # |bits| above this: NaN


@ti.func
def is_present(a: ti.f32) -> ti.i32:
    """1 if a is a number (not NaN), else 0."""
    return ti.cast((ti.bit_cast(a, ti.i32) & ABS_MASK) <= INF_BITS, ti.i32)


def make_missing_metric(periods: tuple[float, ...], metric: str):
    """``dist(v, w, i)``: the module docstring's distance over the present components of v.
    A vector with no present component is at +inf from every unit."""
    wrap_diff = make_wrap_diff(periods)

    @ti.func
    def dist(v: ti.template(), w: ti.template(), i: ti.i32) -> ti.f32:
        d = 0.0
        p = 0
        if ti.static(metric == "cosine"):
            dot = 0.0
            nw = 0.0
            nv = 0.0
            for k in ti.static(range(v.n)):
                ok = is_present(v[k])
                p += ok
                a = ti.select(ok, v[k], 0.0)
                b = ti.select(ok, w[i, k], 0.0)
                dot += a * b
                nw += b * b
                nv += a * a
            d = 1.0 - dot / ti.sqrt(ti.max(nv * nw, TINY))
        else:
            for k in ti.static(range(v.n)):
                ok = is_present(v[k])
                p += ok
                e = ti.select(ok, wrap_diff(v[k], w[i, k], k), 0.0)
                if ti.static(metric == "euclidean"):
                    d += e * e
                else:
                    d += ti.abs(e)
            d *= ti.cast(v.n, ti.f32) / ti.cast(ti.max(p, 1), ti.f32)  # exactly 1 when none is missing
        return ti.select(p > 0, d, ti.math.inf)

    return dist


def make_missing_moves(periods: tuple[float, ...]) -> SimpleNamespace:
    """``move_toward(w, i, v, c)``: w_ik <- w_ik + c (v_k - w_ik) for the present k (wrapped into
    [0, period) along periodic dims, as :func:`cortexsim.kernels.blocks.make_blocks`); absent k
    unchanged.  ``stimulus(x, t, n)`` as there."""
    D = len(periods)
    ops = make_blocks(periods)  # its stimulus and wrapping, so both read a sample alike
    wrap_diff, wrap_value = ops.wrap_diff, ops.wrap_value

    @ti.func
    def move_toward(w: ti.template(), i: ti.i32, v: ti.template(), c: ti.f32):
        for k in ti.static(range(D)):
            moved = wrap_value(w[i, k] + c * wrap_diff(v[k], w[i, k], k), k)
            w[i, k] = ti.select(is_present(v[k]), moved, w[i, k])

    return SimpleNamespace(dim=D, stimulus=ops.stimulus, move_toward=move_toward)


@lru_cache(maxsize=None)
def _bmu_missing_kernel(dim: int, periods: tuple[float, ...], metric: str):
    return make_bmu2_kernel(dim, make_missing_metric(periods, metric))


def find_bmus_missing(weights: np.ndarray, samples: np.ndarray, periods: tuple[float, ...],
                      metric: str = "euclidean", arch: str | None = None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Winner, second winner and compared winner distance (squared for Euclidean, rescaled by
    n / p) of samples that may hold NaN; parallel over samples.  On rows without NaN the
    numbers equal :func:`cortexsim.kernels.som_metrics.find_bmus_metric`'s."""
    return search_bmus(_bmu_missing_kernel, weights, samples, periods, metric, arch)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(_bmu_missing_kernel.cache_clear)
