"""Exact online Kohonen steps in blocks: search ahead for a block, then replay it.

The online rule (Schulten & Zeller eqs. [1], [7], [9]) is a strict sequence:
stimulus t+1 must see the weights after stimulus t.  Late in training the
update window ||j - s|| <= truncate sigma touches a few hundred units, while
the winner search of eq. [1] still reads every unit, so the search is nearly
all the work, and it reads the whole codebook once per stimulus.

A block of L stimuli t0 .. t0+L-1 is therefore run in two phases:

1. **Search ahead.**  The units are cut into parts (contiguous index ranges);
   for every part p and stimulus b of the block, the nearest unit c(b, p) of
   the part under the weights at the block's start, with its distance (ties:
   the lower index).  One pass over the codebook serves all L stimuli: each
   unit's weights are read once and compared with L stimuli held in registers.
2. **Replay.**  The L steps in order.  Step b's winner is the arg-min over

   * c(b, p) for every part whose c(b, p) has not moved in this block (its
     distance is still the one found in phase 1: no unit of that part that
     has not moved can be nearer, and ties go to the lower index as before);
   * a fresh scan of every part whose c(b, p) has moved;
   * every unit moved by an earlier step of the block, at its current weights.

   The winner is then exactly the one a full scan finds (the same distances,
   computed by the same function, and the same tie rule), and the update is
   the serial kernel's.  So winners and weights equal the serial kernel's bit
   for bit (``tests/test_som_candidates.py``).

The re-checks grow with the block (step b re-checks the units moved by steps
0 .. b-1), so :func:`make_candidate_steps` picks, per block, the longest of
``BLOCKS`` whose expected re-checks, (L - 1)/2 windows of pi (truncate sigma)^2
units, stay under ``RECHECK_SHARE`` of the sheet; early in training (large
sigma) no block qualifies and the step is an ordinary one.  Measured numbers
and the choice of these constants: docs/architecture.md, "Search ahead".
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import math
from types import SimpleNamespace
from typing import Callable

import taichi as ti

from .blocks import make_nearest_in_range
from .sheet_lattice import disc_half_width
from .two_core import lower_pair

BLOCKS = (8,)            # block lengths compiled (each a register-blocked search; each costs compile time)
PARTS = 16              # index ranges of the search-ahead minima
RECHECK_SHARE = 0.05    # a block may expect to re-check at most this share of the sheet per step
MIN_UNITS = 512         # smaller sheets: ordinary steps only (no gain measured at 16 x 16)


def recheck_share(n_units: int) -> float:
    """The ``share`` argument of ``plan`` for a sheet of n_units (0: ordinary steps only)."""
    return RECHECK_SHARE if n_units >= MIN_UNITS else 0.0


def make_candidate_steps(height: int, width: int, dim: int, n_match: int, ops: SimpleNamespace,
                         torus: bool, truncate: float, step_window: Callable,
                         blocks: bool = True, chunks: bool = False) -> SimpleNamespace:
    """Taichi functions of the block scheme for an H x W sheet (rectangular, Gaussian).

    ``blocks`` = False compiles ordinary steps only (``winner`` a full scan,
    ``update`` without the moved list): the kernel of a small sheet.
    ``chunks``: move a row's units C at a time, unrolled, which the compiler
    vectorises where ``ops`` works on columns (:mod:`.columns`); it costs
    compile time, so small sheets go unit by unit.

    ``plan(sigma, t, t1, share)``
        (L, kind): the block starting at step t, kind >= 0 the index into
        BLOCKS of its length L, kind = -1 an ordinary single step (L = 1);
        share: the largest expected re-checks per step as a share of the
        sheet (RECHECK_SHARE; 0: no blocks).  Any plan gives the same result;
        it only decides the speed.
    ``search(w, x, cd, ci, t0, kind, p_lo, p_hi)``
        phase 1 for parts p_lo <= p < p_hi: cd[b, p], ci[b, p].
    ``winner(w, vm, b, kind, cd, ci, stamp, moved, n_moved, epoch)``
        phase 2's arg-min for step b of a block of this kind (vm: the
        stimulus's matched dimensions); kind < 0: a full scan, eq. [1].
    ``update(w, x, sigma, eps, t, s, h_row, h_col, stamp, moved, n_moved, epoch, track)``
        eq. [7] for step t with winner s (the serial kernel's loop), a row's
        units in contiguous runs moved C at a time (vector instructions where
        ``ops`` works on columns, :mod:`.columns`); with
        track = 1 each unit moved for the first time in the block (stamp !=
        epoch) is appended to ``moved``; returns the new n_moved.
    ``move_row(w, v, hy, h_col, h_len, c_base, base, sx, xlo, a, b)``
        eq. [7] on one row of the window (``update``'s inner loop; the
        two-thread kernel's rows).
    ``parts``
        the number of parts (min(PARTS, N)).
    """
    H, W, D, M = height, width, dim, n_match
    N = H * W
    P = min(PARTS, N)
    trunc = float(truncate)
    nearest = make_nearest_in_range(ops.sq_dist)
    window_area_factor = math.pi * trunc * trunc

    @ti.func
    def part_lo(p: ti.i32) -> ti.i32:
        return (p * N) // P

    @ti.func
    def plan(sigma: ti.template(), t: ti.i32, t1: ti.i32, share: ti.f32):
        area = ti.min(ti.cast(N, ti.f32), window_area_factor * sigma[t] * sigma[t])
        L = 1
        kind = -1
        for q in ti.static(range(len(BLOCKS))):
            if t + BLOCKS[q] <= t1 and 0.5 * (BLOCKS[q] - 1) * area <= share * N:
                L = BLOCKS[q]
                kind = q
        return L, kind

    def make_search(B: int) -> Callable:
        @ti.func
        def search_parts(w: ti.template(), x: ti.template(), cd: ti.template(), ci: ti.template(),
                         t0: ti.i32, p_lo: ti.i32, p_hi: ti.i32):
            vs = [ops.stimulus(x, t0 + b, M) for b in ti.static(range(B))]
            for p in range(p_lo, p_hi):
                lo = part_lo(p)
                bd = ti.Vector([ti.math.inf] * B)
                bi = ti.Vector([lo] * B)  # an all-NaN part: (inf, lo), as the ranged scan
                for i in range(lo, part_lo(p + 1)):
                    for b in ti.static(range(B)):
                        d = ops.sq_dist(vs[b], w, i)
                        if d < bd[b]:
                            bd[b] = d
                            bi[b] = i
                for b in ti.static(range(B)):
                    cd[b, p] = bd[b]
                    ci[b, p] = bi[b]

        return search_parts

    searches = [make_search(B) for B in BLOCKS]

    @ti.func
    def search(w: ti.template(), x: ti.template(), cd: ti.template(), ci: ti.template(), t0: ti.i32,
               kind: ti.i32, p_lo: ti.i32, p_hi: ti.i32):
        for q in ti.static(range(len(BLOCKS))):
            if kind == q:
                searches[q](w, x, cd, ci, t0, p_lo, p_hi)

    @ti.func
    def lower(d: ti.f32, i: ti.i32, best: ti.f32, s: ti.i32):
        """(best, s) or (d, i), whichever is lower (ties: the lower unit)."""
        return lower_pair(best, s, d, i)

    @ti.func
    def winner(w: ti.template(), vm: ti.template(), b: ti.i32, kind: ti.i32, cd: ti.template(),
               ci: ti.template(), stamp: ti.template(), moved: ti.template(), n_moved: ti.i32,
               epoch: ti.i32) -> ti.i32:
        best = ti.math.inf
        s = 0
        # an ordinary step (kind < 0) is one part, the whole sheet, scanned: one call site of the
        # scan for both kinds (each inlined copy costs compile time)
        n_parts = 1
        if ti.static(blocks):
            if kind >= 0:
                n_parts = P
        for p in range(n_parts):
            lo = 0
            hi = N
            scan = 1
            if ti.static(blocks):
                if kind >= 0:
                    lo = part_lo(p)
                    hi = part_lo(p + 1)
                    c = ci[b, p]
                    if stamp[c] != epoch:
                        scan = 0
                        best, s = lower(cd[b, p], c, best, s)
            if scan == 1:  # an ordinary step, or the part's nearest has moved: scan afresh
                d, u = nearest(w, vm, lo, hi)
                best, s = lower(d, u, best, s)
        if ti.static(blocks):
            for q in range(n_moved):
                j = moved[q]
                best, s = lower(ops.sq_dist(vm, w, j), j, best, s)
        return s

    C = 8  # units per chunk of a run (SIMD lanes)

    @ti.func
    def run(w: ti.template(), v: ti.template(), hy: ti.f32, h_col: ti.template(), h_len: ti.template(),
            j_lo: ti.i32, c_lo: ti.i32, n: ti.i32):
        """eq. [7] for units j_lo .. j_lo + n - 1 (n > 0) with h = hy h_col[c_lo ..] (h_len entries)."""
        done = 0
        if ti.static(chunks and N >= C and h_len >= C):
            for ii in range(n // C):
                # clamped (no-ops) so that the compiler can prove C consecutive addresses
                j0 = ti.min(ti.max(j_lo + ii * C, 0), N - C)
                c0 = ti.min(ti.max(c_lo + ii * C, 0), h_len - C)
                hc = ti.Vector([hy * h_col[c0 + u] for u in ti.static(range(C))])
                for k in ti.static(range(D)):
                    # the chunk's loads before its stores: one vector per dimension
                    old = ti.Vector([ops.weight(w, j0 + u, k) for u in ti.static(range(C))])
                    for u in ti.static(range(C)):
                        ops.set_weight(w, j0 + u, k,
                                       ops.wrap_value(old[u] + hc[u] * ops.wrap_diff(v[k], old[u], k), k))
            done = n - n % C
        for q in range(done, n):
            ops.move_toward(w, j_lo + q, v, hy * h_col[c_lo + q])

    @ti.func
    def row_runs(sx: ti.i32, a: ti.i32, b: ti.i32, q: ti.i32):
        """Run q of the columns sx + dx, a <= dx < b, of a row: (lo, hi, first unit's offset)
        with the units at row start + offset + dx for lo <= dx < hi.  On a torus a row
        wraps at most once each way: three runs (shifted by W, 0, -W), some empty."""
        shift = 0
        if ti.static(torus):
            shift = W - q * W
        return ti.max(a, -sx - shift), ti.min(b, W - sx - shift), sx + shift

    @ti.func
    def move_row(w: ti.template(), v: ti.template(), hy: ti.f32, h_col: ti.template(), h_len: ti.template(),
                 c_base: ti.i32, base: ti.i32, sx: ti.i32, xlo: ti.i32, a: ti.i32, b: ti.i32):
        """eq. [7] for the units of sheet row ``base`` // W at column offsets a <= dx < b from
        the winner's column sx, h = hy h_col[c_base + dx - xlo].  Contiguous runs, so that
        the compiler vectorises them (a table of wrapped columns would be a gather)."""
        for q in range(3 if torus else 1):
            lo, hi, off = row_runs(sx, a, b, q)
            if hi > lo:
                run(w, v, hy, h_col, h_len, base + off + lo, c_base + lo - xlo, hi - lo)

    @ti.func
    def track_row(stamp: ti.template(), moved: ti.template(), n: ti.i32, epoch: ti.i32, base: ti.i32,
                  sx: ti.i32, a: ti.i32, b: ti.i32) -> ti.i32:
        """Append the units of move_row's row moved for the first time in this block to ``moved``."""
        for q in range(3 if torus else 1):
            lo, hi, off = row_runs(sx, a, b, q)
            for dx in range(lo, hi):
                j = base + off + dx
                if stamp[j] != epoch:
                    stamp[j] = epoch
                    moved[n] = j
                    n += 1
        return n

    @ti.func
    def update(w: ti.template(), x: ti.template(), sigma: ti.template(), eps: ti.template(), t: ti.i32,
               s: ti.i32, h_row: ti.template(), h_col: ti.template(), stamp: ti.template(), moved: ti.template(), n_moved: ti.i32, epoch: ti.i32,
               track: ti.i32) -> ti.i32:
        v = ops.stimulus(x, t, D)
        cut2, inv, sy, sx, ylo, yhi, xlo, xhi = step_window(sigma[t], s)
        # the Gaussian of eq. [9] factorises: exp(-(dx^2+dy^2)/2s^2) =
        # exp(-dx^2/2s^2) exp(-dy^2/2s^2): (H + W) exps instead of H * W.
        for dy in range(ylo, yhi):
            h_row[dy - ylo] = ti.exp(ti.cast(dy * dy, ti.f32) * inv)
        for dx in range(xlo, xhi):
            h_col[dx - xlo] = eps[t] * ti.exp(ti.cast(dx * dx, ti.f32) * inv)
        n = n_moved
        for dy in range(ylo, yhi):
            rem = cut2 - ti.cast(dy * dy, ti.f32)
            if rem >= 0.0:
                # the row's part of the disc dx^2 + dy^2 <= (truncate*sigma)^2
                m = disc_half_width(rem)
                yy = sy + dy
                if ti.static(torus):
                    yy = (yy + H) % H
                base = yy * W
                hy = h_row[dy - ylo]
                a = ti.max(xlo, -m)
                b = ti.min(xhi, m + 1)
                move_row(w, v, hy, h_col, W + 1, 0, base, sx, xlo, a, b)
                if ti.static(blocks):
                    if track == 1:
                        n = track_row(stamp, moved, n, epoch, base, sx, a, b)
        return n

    return SimpleNamespace(plan=plan, search=search, winner=winner, update=update, move_row=move_row, parts=P,
                           max_block=max(BLOCKS))
