"""Building blocks of every kernel: distances, the move toward a stimulus, arg-mins.

All of them are Taichi functions (inlined into the kernels that call them)
specialised by :func:`make_blocks` on the periods of the input dimensions, so
that a non-periodic dimension costs nothing and the loops over dimensions
unroll.  A stimulus is passed as a Taichi vector (``stimulus(x, t, n)``): read
once, it stays in registers while the units are scanned, instead of being
reloaded for every unit (the compiler cannot prove that the weight writes
leave ``x`` alone).

The squared distance along a periodic dimension is taken the shortest way
round, and a moved prototype is wrapped back into [0, period): the winner
search of Schulten & Zeller eq. [1] and the update of eq. [7] on the torus of
a periodic input (the retina's x, y).

Arg-mins keep the lowest index on ties, as numpy.argmin, in every mode and on
every backend.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from types import SimpleNamespace
from typing import Callable

import taichi as ti

from .geometry import make_wrap_diff, make_wrap_value

BLOCK = 64  # units (or partial minima) one thread scans in a level of the blocked arg-min
LANES = 8   # independent running minima of the serial arg-min


def blocked_levels(n: int) -> list[int]:
    """Sizes of the successive partial-minimum arrays of the blocked arg-min of n values.

    Level 0 holds one (minimum, index) pair per BLOCK units, level l one per
    BLOCK pairs of level l - 1, until at most BLOCK pairs remain; empty when
    n <= BLOCK (one thread scans everything).
    """
    sizes = []
    while n > BLOCK:
        n = (n + BLOCK - 1) // BLOCK
        sizes.append(n)
    return sizes


@ti.func
def argmin_of_partials(vals: ti.template(), idx: ti.template(), level: ti.i32, lo: ti.i32,
                       hi: ti.i32):
    """The least of the partial minima vals[level, lo:hi] and its unit idx[level, .].

    Strict comparison: of equal minima the earlier wins, and since the partials
    are in unit order, that is the lower unit index.
    """
    best = ti.math.inf
    unit = 0
    for i in range(lo, hi):
        if vals[level, i] < best:
            best = vals[level, i]
            unit = idx[level, i]
    return best, unit


def make_scan_argmin(dist: Callable) -> Callable:
    """``scan(w, v, lo, hi)``: (min, i) of ``dist(v, w, i)`` over lo <= i < hi, one running
    minimum (strict comparison: ties keep the lowest i).  ``dist`` is any Taichi function
    of (vector, weights, row): the squared distance here, a SOM metric elsewhere."""

    @ti.func
    def scan(w: ti.template(), v: ti.template(), lo: ti.i32, hi: ti.i32):
        best = ti.math.inf
        unit = lo
        for i in range(lo, hi):
            d = dist(v, w, i)
            if d < best:
                best = d
                unit = i
        return best, unit

    return scan


def make_nearest_in_range(sq_dist: Callable) -> Callable:
    """``nearest(w, v, lo, hi)``: (min, i) of sq_dist(v, w, i) over lo <= i < hi.

    LANES independent running minima (unit lo + i in lane i % LANES), merged
    keeping the lower index on equal distances (ties to the lowest index, as
    numpy.argmin).  The serial search (``nearest_unit`` of :func:`make_blocks`) is
    this over all units; the two-thread kernels (:mod:`.two_core`) run it on their halves.  An empty or all-NaN range gives
    (inf, lo).
    """

    @ti.func
    def nearest(w: ti.template(), v: ti.template(), lo: ti.i32, hi: ti.i32):
        bv = ti.Vector([ti.math.inf] * LANES)
        bi = ti.Vector([lo] * LANES)
        n = hi - lo
        for ii in range(n // LANES):
            for u in ti.static(range(LANES)):
                i = lo + ii * LANES + u
                d = sq_dist(v, w, i)
                if d < bv[u]:
                    bv[u] = d
                    bi[u] = i
        for i in range(lo + n - n % LANES, hi):
            d = sq_dist(v, w, i)
            if d < bv[0]:
                bv[0] = d
                bi[0] = i
        best = bv[0]
        s = bi[0]
        for u in ti.static(range(1, LANES)):
            if bv[u] < best or (bv[u] == best and bi[u] < s):
                best = bv[u]
                s = bi[u]
        return best, s

    return nearest


def make_blocks(periods: tuple[float, ...], columns=None) -> SimpleNamespace:
    """The building blocks for inputs with these per-dimension periods (0: open).

    Returns a namespace of Taichi functions:

    ``stimulus(x, t, n)``
        row t of the (T, D) ndarray x, its first n dimensions, as a vector.
    ``sq_dist(v, w, i)``
        ||v - w_i||^2 over the dimensions of the vector v (the first len(v)
        of w), periodic dimensions the shortest way round.
    ``move_toward(w, i, v, c)``
        w_i <- w_i + c (v - w_i) over all dimensions, wrapped into [0, period)
        along periodic ones: Schulten & Zeller eq. [7] with c = eps h_is, and
        the neural-gas step with c = eps exp(-k_i / lambda).
    ``scan_argmin(w, v, lo, hi)``
        (min, i) of sq_dist(v, w, i) over lo <= i < hi, one running minimum
        (:func:`make_scan_argmin`): a thread's block of the parallel winner search.
    ``nearest_unit(w, v, n)``
        arg-min of sq_dist over all n units with LANES running minima (unit i
        in lane i % LANES), merged in index order: the serial winner search.
        The lanes' compare-and-keep chains do not wait on each other
        (2x faster than one running minimum at 65,536 5-D units).

    ``weight(w, i, k)``, ``set_weight(w, i, k, value)``
        one weight w_ik: every function above reads and writes through them.

    Also ``wrap_diff(a, b, k)`` and ``wrap_value(x, k)`` of
    :mod:`cortexsim.kernels.geometry`.

    ``columns``: a :class:`cortexsim.kernels.columns.WorkingColumns`; the
    functions then work on its fields, one per dimension, and ignore their
    ``w`` argument (kept so that the same call sites compile for both).
    """
    D = len(periods)
    wrap_diff = make_wrap_diff(periods)
    wrap_value = make_wrap_value(periods)

    @ti.func
    def stimulus(x: ti.template(), t: ti.i32, n: ti.template()):
        return ti.Vector([x[t, k] for k in ti.static(range(n))])

    if columns is not None:
        # the weights are the column fields of :mod:`.columns`; the ``w`` argument is not read
        cols = columns.fields

        @ti.func
        def weight(w: ti.template(), i: ti.i32, k: ti.template()) -> ti.f32:
            return cols[k][i]

        @ti.func
        def set_weight(w: ti.template(), i: ti.i32, k: ti.template(), value: ti.f32):
            cols[k][i] = value
    else:
        @ti.func
        def weight(w: ti.template(), i: ti.i32, k: ti.template()) -> ti.f32:
            return w[i, k]

        @ti.func
        def set_weight(w: ti.template(), i: ti.i32, k: ti.template(), value: ti.f32):
            w[i, k] = value

    @ti.func
    def sq_dist(v: ti.template(), w: ti.template(), i: ti.i32) -> ti.f32:
        d = 0.0
        for k in ti.static(range(v.n)):
            e = wrap_diff(v[k], weight(w, i, k), k)
            d += e * e
        return d

    @ti.func
    def move_toward(w: ti.template(), i: ti.i32, v: ti.template(), c: ti.f32):
        for k in ti.static(range(D)):
            old = weight(w, i, k)
            set_weight(w, i, k, wrap_value(old + c * wrap_diff(v[k], old, k), k))

    scan_argmin = make_scan_argmin(sq_dist)

    nearest_in_range = make_nearest_in_range(sq_dist)

    @ti.func
    def nearest_unit(w: ti.template(), v: ti.template(), n: ti.template()) -> ti.i32:
        _best, s = nearest_in_range(w, v, 0, n)
        return s

    return SimpleNamespace(dim=D, wrap_diff=wrap_diff, wrap_value=wrap_value,
                           stimulus=stimulus, sq_dist=sq_dist, move_toward=move_toward,
                           weight=weight, set_weight=set_weight,
                           scan_argmin=scan_argmin, nearest_unit=nearest_unit)
