"""The online SOM kernel for every choice of lattice, neighbourhood and metric.

Online Kohonen step (Schulten & Zeller eqs. [1], [7]): winner s = argmin_j
d(v, w_j) (:mod:`.som_metrics`), then every unit moves

    w_j += eps(t) h(||j - s||, sigma(t)) (v - w_j)                       [7]

with ||j - s|| on a rectangular or hexagonal lattice (plane or torus; the
positions and minimum image of :mod:`cortexsim.models.lattice`; the Taichi
side is :mod:`.sheet_lattice`) and h one of

    gaussian      exp(-d^2 / 2 sigma^2)                           (eq. [9]; d <= truncate sigma)
    bubble        1 if d <= sigma, else 0
    triangle      max(0, 1 - d / sigma)
    mexican_hat   (1 - d^2 / sigma^2) exp(-d^2 / 2 sigma^2)       (d <= truncate sigma)

(bubble and triangle are radial, on the lattice distance, where MiniSom's are
separable squares).  Every choice is a compile-time constant of its cached
kernel: no Python runs per step.  The default (rectangular, Gaussian,
Euclidean) keeps :mod:`.som`'s faster factorised kernel; the models pick.
The parallel mode is :mod:`.parallel_online`'s, with this metric's scan.

``missing=True`` compiles the NaN-aware kernel of :mod:`.som_missing`: the
winner by the distance over the present components (rescaled by n / p), and
eq. [7] applied to the present components only; on stimuli without NaN it
computes the ordinary kernel's terms (bit-identical weights in the tests).
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import taichi as ti

from .blocks import make_blocks, make_scan_argmin
from .parallel_online import ParallelOnlineKernel, windowed_sheet
from .sheet_lattice import NEIGHBORHOODS, make_lattice, make_neighborhood, support_radius
from .som_metrics import make_metric
from .som_missing import make_missing_metric, make_missing_moves

__all__ = ["NEIGHBORHOODS", "SomVariantKernel", "make_som_variant_kernel"]


class SomVariantKernel:
    """Compiled online-SOM kernels for one sheet structure and choice of lattice,
    neighbourhood and metric (use :func:`make_som_variant_kernel`)."""

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                 lattice: str, neighborhood: str, metric: str, mode: str, truncate: float,
                 n_match: int | None = None, unroll: int = 8, missing: bool = False):
        self.mode, self.unroll = mode, unroll
        D, N = dim, height * width
        M = dim if n_match is None else n_match
        ops = make_missing_moves(periods) if missing else make_blocks(periods)
        dist = (make_missing_metric if missing else make_metric)(periods[:M], metric)
        sheet = make_lattice(height, width, torus, lattice)
        h_of = make_neighborhood(neighborhood)
        reach = support_radius(neighborhood, truncate)
        nearest = make_scan_argmin(dist)

        @ti.kernel
        def train_serial(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         t0: ti.i32, t1: ti.i32):
            ti.loop_config(serialize=True)
            for t in range(t0, t1):
                best, s = nearest(w, ops.stimulus(x, t, M), 0, N)  # eq. [1]
                winners[t] = s
                v = ops.stimulus(x, t, D)
                sg = sigma[t]
                cut = reach * sg
                ylo, yhi, xlo, xhi = sheet.reach_window(s, cut)
                for dy in range(ylo, yhi):
                    for dx in range(xlo, xhi):
                        j = sheet.unit_at(s, dy, dx)
                        d2 = sheet.d2(j, s)
                        if d2 <= cut * cut:
                            ops.move_toward(w, j, v, eps[t] * h_of(d2, sg))  # eq. [7]

        # parallel mode: the blocked arg-min with this metric's scan, then eq. [7] for all units
        self._parallel = ParallelOnlineKernel(N, D, M, ops, nearest, sheet.d2, h_of, reach, unroll,
                                              sheet=windowed_sheet(N, sheet))
        self._train_serial = train_serial

    def train(self, w, x, sigma, eps, winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 (arguments as :meth:`cortexsim.kernels.som.SomKernel.train`)."""
        if t1 <= t0:
            return
        if self.mode == "serial":
            self._train_serial(w, x, sigma, eps, winners, t0, t1)
            return
        self._parallel.train(w, x, sigma, eps, winners, t0, t1)


@lru_cache(maxsize=64)
def make_som_variant_kernel(height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                            lattice: str, neighborhood: str, metric: str, mode: str,
                            truncate: float = 4.0, n_match: int | None = None,
                            missing: bool = False) -> SomVariantKernel:
    """A cached :class:`SomVariantKernel` (compiled on first use); ``missing``: NaN-aware."""
    if neighborhood not in NEIGHBORHOODS:
        raise ValueError(f"neighborhood must be one of {NEIGHBORHOODS}, got {neighborhood!r}")
    if height < 1 or width < 1:
        raise ValueError("sheet height and width must be >= 1")
    return SomVariantKernel(height, width, dim, periods, torus, lattice, neighborhood, metric, mode,
                            float(truncate), n_match=n_match, missing=bool(missing))


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_som_variant_kernel.cache_clear)
