"""Compile-time geometry of the input space: periodic differences and wrapping.

A periodic input dimension (an angle, or the retina's x, y on a torus) takes
differences the shortest way round and keeps values in [0, period).  The
helpers return Taichi functions specialised on Python constants, so that a
non-periodic dimension costs nothing.  :mod:`.blocks` builds the distances and
updates on them; the sheet's lattice distances are in :mod:`.som`.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from typing import Sequence

import taichi as ti


def normalise_periods(periods: Sequence[float | None] | None, dim: int) -> tuple[float, ...]:
    """Periods as a tuple of floats, 0.0 for a non-periodic dimension."""
    if periods is None:
        return (0.0,) * dim
    out = tuple(0.0 if p is None else float(p) for p in periods)
    if len(out) != dim:
        raise ValueError(f"periods must have {dim} entries (one per input dimension), got {len(out)}")
    if any(p < 0 for p in out):
        raise ValueError("periods must be positive or None")
    return out


def make_wrap_diff(periods: tuple[float, ...]):
    """``diff(a, b, k)`` = a - b along dimension k, the shortest way round if periodic."""

    @ti.func
    def wrap_diff(a: ti.f32, b: ti.f32, k: ti.template()) -> ti.f32:
        d = a - b
        if ti.static(periods[k] > 0.0):
            p = ti.static(periods[k])
            d -= p * ti.round(d / p)
        return d

    return wrap_diff


def make_wrap_value(periods: tuple[float, ...]):
    """``wrap(x, k)`` maps x into [0, period) along a periodic dimension k."""

    @ti.func
    def wrap_value(x: ti.f32, k: ti.template()) -> ti.f32:
        y = x
        if ti.static(periods[k] > 0.0):
            p = ti.static(periods[k])
            y = x - p * ti.floor(x / p)
            if y >= p:  # floor rounding can leave y == p in float32
                y -= p
        return y

    return wrap_value
