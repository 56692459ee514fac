"""The SOM sheet's lattice and neighbourhood functions, as Taichi functions.

Lattice distance ||j - s|| between units j, s of an H x W sheet, rectangular
or hexagonal (odd rows shifted by 1/2, rows sqrt(3)/2 apart), on a plane or a
torus (minimum image; the numpy side is :mod:`cortexsim.models.lattice`), and
the neighbourhood h of Schulten & Zeller eq. [7]:

    gaussian      exp(-d^2 / 2 sigma^2)                           (eq. [9]; d <= truncate sigma)
    bubble        1 if d <= sigma, else 0
    triangle      max(0, 1 - d / sigma)
    mexican_hat   (1 - d^2 / sigma^2) exp(-d^2 / 2 sigma^2)       (d <= truncate sigma)

Shared by the online kernels (:mod:`.som`, :mod:`.som_variants`) and the
batch map (:mod:`.som_batch`).
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import math
from types import SimpleNamespace
from typing import Callable

import taichi as ti

NEIGHBORHOODS = ("gaussian", "bubble", "triangle", "mexican_hat")
HEX_PITCH = math.sqrt(3.0) / 2.0


def support_radius(neighborhood: str, truncate: float) -> float:
    """Lattice radius (in units of sigma) beyond which h is taken as 0."""
    return 1.0 if neighborhood in ("bubble", "triangle") else float(truncate)


def make_lattice(height: int, width: int, torus: bool, lattice: str) -> SimpleNamespace:
    """Taichi functions of the sheet.

    ``d2(j, s)``
        squared lattice distance ||j - s||^2.
    ``window(c, r, size)``
        offsets [lo, hi) within r of coordinate c along an axis of ``size``,
        each unit once (clipped at a plane's edges).
    ``reach_window(s, cut)``
        (ylo, yhi, xlo, xhi): the row and column offsets of the bounding box of
        the disc ||j - s|| <= cut (a hexagonal row's shift widens it by 1/2).
    ``unit_at(s, dy, dx)``
        the unit at offset (dy, dx) from unit s (wrapped on a torus).
    """
    H, W = height, width
    hexagonal = lattice == "hexagonal"
    row_pitch = HEX_PITCH if hexagonal else 1.0
    col_slack = 0.5 if hexagonal else 0.0  # shifted rows: |dx| >= |dc| - 1/2

    @ti.func
    def d2(j: ti.i32, s: ti.i32) -> ti.f32:
        rj = j // W
        rs = s // W
        dy = ti.cast(rj - rs, ti.f32)
        dx = ti.cast(j % W - s % W, ti.f32)
        if ti.static(hexagonal):
            dx += 0.5 * ti.cast(rj % 2 - rs % 2, ti.f32)
        if ti.static(torus):
            dx -= W * ti.round(dx / W)
            dy -= H * ti.round(dy / H)
        if ti.static(hexagonal):
            dy *= HEX_PITCH
        return dx * dx + dy * dy

    @ti.func
    def window(c: ti.i32, r: ti.i32, size: ti.i32):
        lo = -r
        hi = r + 1
        if ti.static(torus):
            if 2 * r + 1 >= size:  # the window wraps onto itself: take each unit once
                lo = -(size // 2)
                hi = lo + size
        else:
            lo = ti.max(-r, -c)
            hi = ti.min(r, size - 1 - c) + 1
        return lo, hi

    @ti.func
    def reach_window(s: ti.i32, cut: ti.f32):
        ylo, yhi = window(s // W, ti.cast(ti.floor(cut / row_pitch), ti.i32), H)
        xlo, xhi = window(s % W, ti.cast(ti.floor(cut + col_slack), ti.i32), W)
        return ylo, yhi, xlo, xhi

    @ti.func
    def unit_at(s: ti.i32, dy: ti.i32, dx: ti.i32) -> ti.i32:
        yy = s // W + dy
        xx = s % W + dx
        if ti.static(torus):
            yy = (yy + H) % H
            xx = (xx + W) % W
        return yy * W + xx

    return SimpleNamespace(d2=d2, window=window, reach_window=reach_window, unit_at=unit_at)


@ti.func
def disc_half_width(rem: ti.f32) -> ti.i32:
    """The largest integer m with m^2 <= rem (rem >= 0): a row's half-width in the disc
    dx^2 + dy^2 <= cut^2, rem = cut^2 - dy^2.  The sqrt is corrected by one either way, so
    the units are exactly those a per-pair test would take (integer squares are exact in
    float32)."""
    m = ti.cast(ti.floor(ti.sqrt(rem)), ti.i32)
    if ti.cast((m + 1) * (m + 1), ti.f32) <= rem:
        m += 1
    if ti.cast(m * m, ti.f32) > rem:
        m -= 1
    return m


def make_truncated_window(height: int, width: int, torus: bool, truncate: float) -> Callable:
    """``step_window(sg, s)`` of the rectangular online step (Schulten & Zeller eqs. [7], [9]):
    (cut2, inv, sy, sx, ylo, yhi, xlo, xhi) with cut2 = (truncate sg)^2, inv = -1 / (2 sg^2),
    (sy, sx) the winner's row and column and the row/column offset windows of radius
    floor(truncate sg) around it (:func:`make_lattice` ``window``)."""
    H, W, trunc = height, width, float(truncate)
    window = make_lattice(height, width, torus, "rectangular").window

    @ti.func
    def step_window(sg: ti.f32, s: ti.i32):
        cut2 = (trunc * sg) * (trunc * sg)
        r = ti.cast(ti.floor(trunc * sg), ti.i32)
        inv = -0.5 / (sg * sg)
        sy = s // W
        sx = s % W
        ylo, yhi = window(sy, r, H)
        xlo, xhi = window(sx, r, W)
        return cut2, inv, sy, sx, ylo, yhi, xlo, xhi

    return step_window


def make_neighborhood(neighborhood: str) -> Callable:
    """``h(d2, sigma)``: the neighbourhood function of the squared lattice distance."""

    @ti.func
    def h(d2: ti.f32, sg: ti.f32) -> ti.f32:
        out = 0.0
        if ti.static(neighborhood == "gaussian"):
            out = ti.exp(-0.5 * d2 / (sg * sg))
        elif ti.static(neighborhood == "bubble"):
            out = 1.0
        elif ti.static(neighborhood == "triangle"):
            out = ti.max(0.0, 1.0 - ti.sqrt(d2) / sg)
        else:
            out = (1.0 - d2 / (sg * sg)) * ti.exp(-0.5 * d2 / (sg * sg))
        return out

    return h
