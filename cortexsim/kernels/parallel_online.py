"""The parallel mode of the online SOM kernels: blocked arg-min, then all units at once.

Each online step (Schulten & Zeller eqs. [1], [7]) runs as a sequence of
parallel loops: the winner s = argmin_j d(v, w_j) by a blocked reduction
(level 0: each thread scans BLOCK units; further levels: each thread reduces
BLOCK partial minima; then one thread takes the last level's minimum), and
then every unit j within the neighbourhood's reach moves

    w_j += eps(t) h(||j - s||^2, sigma(t)) (v - w_j)                      [7]

in parallel.  The loops must be the kernel's outermost ones (Taichi
parallelises only those), so the factory builds the whole kernel around the
Taichi functions it is given: the distance scan, the lattice distance and the
neighbourhood.  Ties go to the lowest unit index, as numpy.argmin.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from types import SimpleNamespace
from typing import Callable

import taichi as ti

from .blocks import BLOCK, argmin_of_partials, blocked_levels


class ParallelOnlineKernel:
    """Online steps of one sheet in the parallel mode, ``unroll`` steps per launch.

    ``ops``: :func:`cortexsim.kernels.blocks.make_blocks` of the input's periods;
    ``scan(w, v, lo, hi)``: (min, unit) of the compared distance over units
    lo <= j < hi; ``lattice_d2(j, s)``: ||j - s||^2 on the sheet;
    ``h(d2, sigma)``: the neighbourhood; units with d2 > (reach sigma)^2 stay.
    The first ``n_match`` dimensions choose the winner, all ``dim`` move.
    """

    def __init__(self, n_units: int, dim: int, n_match: int, ops: SimpleNamespace, scan: Callable,
                 lattice_d2: Callable, h: Callable, reach: float, unroll: int = 8):
        N, D, M, U = n_units, dim, n_match, unroll
        self.unroll = unroll
        levels = blocked_levels(N)
        self._levels = levels
        n_levels = len(levels)

        @ti.kernel
        def train_parallel(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                           part_min: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           part_unit: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           t0: ti.i32, count: ti.i32):
            # Steps are statically unrolled; step u runs if u < count.
            for u in ti.static(range(U)):
                # level 0: each thread scans BLOCK units of the sheet
                if ti.static(n_levels > 0):
                    for b in range(levels[0]):
                        if u < count:
                            lo = b * BLOCK
                            best, unit = scan(w, ops.stimulus(x, t0 + u, M), lo, ti.min(lo + BLOCK, N))
                            part_min[0, b] = best
                            part_unit[0, b] = unit
                # further levels: reduce BLOCK partial minima per thread
                for lv in ti.static(range(1, n_levels)):
                    for b in range(levels[lv]):
                        if u < count:
                            lo = b * BLOCK
                            best, unit = argmin_of_partials(part_min, part_unit, lv - 1, lo,
                                                            ti.min(lo + BLOCK, levels[lv - 1]))
                            part_min[lv, b] = best
                            part_unit[lv, b] = unit
                ti.loop_config(serialize=True)
                for _ in range(1):
                    if u < count:
                        t = t0 + u
                        s = 0
                        if ti.static(n_levels == 0):
                            best0, s = scan(w, ops.stimulus(x, t, M), 0, N)
                        else:
                            best, s = argmin_of_partials(part_min, part_unit, n_levels - 1, 0,
                                                         levels[n_levels - 1])
                        winners[t] = s
                for j in range(N):  # eq. [7], all units in parallel
                    if u < count:
                        t = t0 + u
                        s = winners[t]
                        sg = sigma[t]
                        d2 = lattice_d2(j, s)
                        if d2 <= (reach * sg) * (reach * sg):
                            ops.move_toward(w, j, ops.stimulus(x, t, D), eps[t] * h(d2, sg))

        self._train_parallel = train_parallel
        self._part_min = None
        self._part_unit = None

    def train(self, w, x, sigma, eps, winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 (arguments as :meth:`cortexsim.kernels.som.SomKernel.train`)."""
        if self._part_min is None:  # one row of partial minima per level
            width = max(self._levels) if self._levels else 1
            rows = max(len(self._levels), 1)
            self._part_min = ti.ndarray(ti.f32, shape=(rows, width))
            self._part_unit = ti.ndarray(ti.i32, shape=(rows, width))
        for t in range(t0, t1, self.unroll):
            self._train_parallel(w, x, sigma, eps, winners, self._part_min, self._part_unit,
                                 t, min(self.unroll, t1 - t))
