"""The parallel mode of the online SOM kernels: blocked arg-min, then all units at once.

Each online step (Schulten & Zeller eqs. [1], [7]) runs as a sequence of
parallel loops: the winner s = argmin_j d(v, w_j) by a blocked reduction
(level 0: each thread scans BLOCK units; further levels: each thread reduces
BLOCK partial minima; then one thread takes the last level's minimum), and
then every unit j within the neighbourhood's reach moves

    w_j += eps(t) h(||j - s||^2, sigma(t)) (v - w_j)                      [7]

in parallel.  Given the sheet (``sheet``: the window of the truncation disc
around s), that last loop runs over the window's units only, as the serial
kernels do: its length is set per step on the device (a range read from an
ndarray), so at 1024 x 1024 a late step starts a few hundred threads, not
10^6.  Each unit moves by the same expression either way, so the results are
bit for bit those of the loop over all N units.

Launches per step: one Python launch runs ``unroll`` steps (8); inside it each
step is L + 2 parallel tasks (L = ``len(blocked_levels(N))`` arg-min levels,
the one-thread final reduction, the update): L = 1 for 65..4,096 units, 2 up
to 262,144 (a 512 x 512 sheet), 3 up to 16.7 M (``tasks_per_step``).  The loops must be the kernel's outermost ones (Taichi
parallelises only those), so the factory builds the whole kernel around the
Taichi functions it is given: the distance scan, the lattice distance and the
neighbourhood.  Ties go to the lowest unit index, as numpy.argmin.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from types import SimpleNamespace
from typing import Callable

import taichi as ti

from .blocks import BLOCK, argmin_of_partials, blocked_levels

#: Sheets with more units than this update the window only (``windowed_sheet``).  A loop
#: whose length is read on the device is launched as a fixed grid (Taichi's default for a
#: dynamic range), so below about that many units the loop over all N is the cheaper one:
#: on lavapipe a 30 x 30 test sheet ran 14x slower windowed (65 s against 4.7 s).
WINDOW_MIN_UNITS = 65_536


def windowed_sheet(n_units: int, sheet: SimpleNamespace) -> SimpleNamespace | None:
    """``sheet`` for a sheet large enough that the windowed update pays, else None."""
    return sheet if n_units > WINDOW_MIN_UNITS else None


class ParallelOnlineKernel:
    """Online steps of one sheet in the parallel mode, ``unroll`` steps per launch.

    ``ops``: :func:`cortexsim.kernels.blocks.make_blocks` of the input's periods;
    ``scan(w, v, lo, hi)``: (min, unit) of the compared distance over units
    lo <= j < hi; ``lattice_d2(j, s)``: ||j - s||^2 on the sheet;
    ``h(d2, sigma)``: the neighbourhood; units with d2 > (reach sigma)^2 stay.
    The first ``n_match`` dimensions choose the winner, all ``dim`` move.
    ``sheet`` (optional, :func:`cortexsim.kernels.sheet_lattice.make_lattice`'s
    namespace: ``reach_window``, ``unit_at``): update only the window's units;
    without it every unit is tested each step.
    """

    def __init__(self, n_units: int, dim: int, n_match: int, ops: SimpleNamespace, scan: Callable,
                 lattice_d2: Callable, h: Callable, reach: float, unroll: int = 8,
                 sheet: SimpleNamespace | None = None):
        N, D, M, U = n_units, dim, n_match, unroll
        self.unroll = unroll
        levels = blocked_levels(N)
        self._levels = levels
        n_levels = len(levels)
        windowed = sheet is not None
        self.windowed = windowed
        self.tasks_per_step = n_levels + 2

        @ti.kernel
        def train_parallel(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                           winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                           part_min: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           part_unit: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           window: ti.types.ndarray(dtype=ti.i32, ndim=2),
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
                    if ti.static(windowed):
                        window[u, 0] = 0  # no update threads for a step beyond count
                    if u < count:
                        t = t0 + u
                        s = 0
                        if ti.static(n_levels == 0):
                            best0, s = scan(w, ops.stimulus(x, t, M), 0, N)
                        else:
                            best, s = argmin_of_partials(part_min, part_unit, n_levels - 1, 0,
                                                         levels[n_levels - 1])
                        winners[t] = s
                        if ti.static(windowed):
                            ylo, yhi, xlo, xhi = sheet.reach_window(s, reach * sigma[t])
                            window[u, 0] = (yhi - ylo) * (xhi - xlo)
                            window[u, 1] = ylo
                            window[u, 2] = xlo
                            window[u, 3] = xhi - xlo
                if ti.static(windowed):
                    for k in range(window[u, 0]):  # eq. [7], the window's units in parallel
                        t = t0 + u
                        s = winners[t]
                        sg = sigma[t]
                        j = sheet.unit_at(s, window[u, 1] + k // window[u, 3], window[u, 2] + k % window[u, 3])
                        d2 = lattice_d2(j, s)
                        if d2 <= (reach * sg) * (reach * sg):
                            ops.move_toward(w, j, ops.stimulus(x, t, D), eps[t] * h(d2, sg))
                else:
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
        self._window = None

    def train(self, w, x, sigma, eps, winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 (arguments as :meth:`cortexsim.kernels.som.SomKernel.train`)."""
        if self._part_min is None:  # one row of partial minima per level
            width = max(self._levels) if self._levels else 1
            rows = max(len(self._levels), 1)
            self._part_min = ti.ndarray(ti.f32, shape=(rows, width))
            self._part_unit = ti.ndarray(ti.i32, shape=(rows, width))
            self._window = ti.ndarray(ti.i32, shape=(self.unroll, 4))  # per step: size, row, column, width
        for t in range(t0, t1, self.unroll):
            self._train_parallel(w, x, sigma, eps, winners, self._part_min, self._part_unit, self._window,
                                 t, min(self.unroll, t1 - t))
