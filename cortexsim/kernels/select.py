"""Selection of the K units nearest to a stimulus, in the order of their ranks.

Neural gas (Martinetz, Berkovich & Schulten 1993) moves unit i by
exp(-k_i / lambda), k_i its rank in distance to the stimulus.  Units of rank
k >= K(t) move by less than ``tol`` of the winner's step and are left out
(:func:`ranks_needed`), so a step only needs the K nearest units, sorted.
Ties in distance keep the lower unit index first (numpy's stable argsort), on
every path below, so the choice of path never changes a result.

Serial mode, two paths, chosen per step by their cost:

* small K, :func:`insert_ranked` while scanning all N units: about
  K (1 + ln(N/K)) units enter the sorted buffer, each shifting ~K/2 entries,
  ~K^2 (1 + ln(N/K)) / 2 shifts on top of the O(N) scan.
* large K, threshold + partial quicksort: (1) all N distances into a scratch
  row, and the r-th nearest of every 8th unit (r ~ K/8 + 2.5 standard
  deviations + 2), an estimate p of the K-th distance from above; (2) the
  units with d <= p (~1.75 K) compacted in index order (if fewer than K,
  all N: rare, still exact); (3) a partial quicksort of them by the key
  (distance, index), then one insertion sort over the leading small ranges,
  which leaves the K smallest keys sorted.  ~0.42 N more work than the scan, whatever K.

The large-K path is taken when K^2 (1 + ln(N/K)) / 2 > 0.42 N; both costs were
measured, see docs/architecture.md ("Kernel design") for the numbers and the
alternatives tried.

Parallel mode: blocks of units each select their own K nearest by insertion
(one thread per block), then one thread merges the sorted blocks in index
order.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import math
from types import SimpleNamespace

import numpy as np
import taichi as ti

METHODS = ("auto", "insert", "quick")


def ranks_needed(lam, tol: float, n_units: int) -> np.ndarray:
    """K(t) = min(N, max(2, floor(lambda ln(1/tol)) + 1)) for each lambda (int32).

    Every unit left out has rank k >= K and an update factor exp(-k/lambda) <
    tol relative to the winner's; all of them together miss at most
    tol / (1 - exp(-1/lambda)) ~ tol (lambda + 1/2) of the winner's step
    (1e-3 at tol = 1e-4, lambda = 10).  At least 2: the competitive Hebbian
    rule needs the two nearest.
    """
    lam = np.asarray(lam, np.float64)
    k = np.floor(lam * math.log(1.0 / tol)) + 1
    return np.clip(k, min(2, n_units), n_units).astype(np.int32)


def max_ranks(lam_max: float, tol: float, n_units: int) -> int:
    """The buffer size a kernel needs for lambda up to ``lam_max``."""
    return int(ranks_needed([lam_max], tol, n_units)[0])


@ti.func
def insert_ranked(buf_dist: ti.template(), buf_unit: ti.template(), row: ti.i32, n: ti.i32,
                  k: ti.i32, d: ti.f32, i: ti.i32) -> ti.i32:
    """Insert (d, i) into the ascending buffer ``row`` of n <= k entries; returns the new n.

    A full buffer drops its k-th entry if (d, i) beats it.  Strict comparisons
    keep earlier (lower-index) entries first on ties.
    """
    nn = n
    take = 1
    if n == k:
        if d >= buf_dist[row, k - 1]:
            take = 0
    if take == 1:
        p = n
        if n == k:
            p = k - 1  # the old k-th entry drops out
        else:
            nn = n + 1
        # no `break` here: it miscompiled inside the serial step loop on Vulkan
        moving = p > 0
        while moving:
            if buf_dist[row, p - 1] > d:
                buf_dist[row, p] = buf_dist[row, p - 1]
                buf_unit[row, p] = buf_unit[row, p - 1]
                p -= 1
                moving = p > 0
            else:
                moving = False
        buf_dist[row, p] = d
        buf_unit[row, p] = i
    return nn


@ti.func
def _consider(buf_dist: ti.template(), buf_unit: ti.template(), n: ti.i32, k: ti.i32,
              kth: ti.f32, d: ti.f32, i: ti.i32):
    """Rank unit i (distance d) into row 0 if it beats the running k-th best ``kth``."""
    nn = n
    tt = kth
    if d < kth or n < k:
        nn = insert_ranked(buf_dist, buf_unit, 0, n, k, d, i)
        if nn == k:
            tt = buf_dist[0, k - 1]
    return nn, tt


@ti.func
def _key_after(da: ti.f32, ia: ti.i32, db: ti.f32, ib: ti.i32) -> ti.i32:
    """(da, ia) after (db, ib) in the order by distance, then unit index."""
    return ti.cast((da > db) | ((da == db) & (ia > ib)), ti.i32)


@ti.func
def _entry_after(buf_dist: ti.template(), buf_unit: ti.template(), a: ti.i32, b: ti.i32) -> ti.i32:
    """Entry a of row 0 after entry b in the order by distance, then unit index."""
    return _key_after(buf_dist[0, a], buf_unit[0, a], buf_dist[0, b], buf_unit[0, b])


@ti.func
def _swap(buf_dist: ti.template(), buf_unit: ti.template(), a: ti.i32, b: ti.i32):
    d = buf_dist[0, a]
    i = buf_unit[0, a]
    buf_dist[0, a] = buf_dist[0, b]
    buf_unit[0, a] = buf_unit[0, b]
    buf_dist[0, b] = d
    buf_unit[0, b] = i


def make_k_nearest(n_units: int, ops: SimpleNamespace, method: str = "auto"):
    """``k_nearest(w, v, cand_dist, cand_unit, k) -> count``, a Taichi function.

    Leaves the k nearest of the n_units prototypes w to the stimulus vector v,
    nearest first, in row 0 of the scratch ndarrays ``cand_dist`` (2, N) f32
    and ``cand_unit`` (3, N + 1) i32, and returns their count (k).
    ``method``: ``"auto"`` the cheaper path per step (module docstring),
    ``"insert"`` or ``"quick"`` one path for every k (tests and timings).
    ``ops``: the :func:`cortexsim.kernels.blocks.make_blocks` of the input.
    """
    if method not in METHODS:
        raise ValueError(f"select must be auto, insert or quick, got {method!r}")
    N = n_units
    sq_dist = ops.sq_dist

    @ti.func
    def by_insertion(w: ti.template(), v: ti.template(), cand_dist: ti.template(),
                     cand_unit: ti.template(), k: ti.i32) -> ti.i32:
        n = 0
        kth = ti.math.inf  # the k-th smallest distance so far: most units fail this test
        # distances 8 units at a time (independent, so they overlap in the
        # pipeline), then the rarely-passed threshold test for each
        for ii in range(N // 8):
            dv = ti.Vector([sq_dist(v, w, ii * 8 + u) for u in ti.static(range(8))])
            for u in ti.static(range(8)):
                n, kth = _consider(cand_dist, cand_unit, n, k, kth, dv[u], ii * 8 + u)
        for i in range(N - N % 8, N):
            n, kth = _consider(cand_dist, cand_unit, n, k, kth, sq_dist(v, w, i), i)
        return n

    @ti.func
    def by_quicksort(w: ti.template(), v: ti.template(), cand_dist: ti.template(),
                     cand_unit: ti.template(), k: ti.i32) -> ti.i32:
        # Scratch: cand_dist row 1 all N distances; row 0 of both first the
        # sample's buffer, then the candidates and the result; cand_unit rows
        # 1, 2 the quicksort's stack of ranges (at most one per pivot, <= N + 1).
        # (1) distances, and the r-th nearest of units 0, 8, 16, ...: among the
        # k nearest of all there are ~k/8 of them (standard deviation ~sqrt(k/8)),
        # so with this margin at least k units lie within p except in ~1 % of the steps
        r = k // 8 + ti.cast(2.5 * ti.sqrt(ti.cast(k, ti.f32) / 8.0), ti.i32) + 2
        m = 0
        p = ti.math.inf
        for ii in range(N // 8):
            dv = ti.Vector([sq_dist(v, w, ii * 8 + u) for u in ti.static(range(8))])
            for u in ti.static(range(8)):
                cand_dist[1, ii * 8 + u] = dv[u]
            m, p = _consider(cand_dist, cand_unit, m, r, p, dv[0], ii * 8)
        for i in range(N - N % 8, N):
            cand_dist[1, i] = sq_dist(v, w, i)
        if m < r:  # fewer than r sampled units: no estimate
            p = ti.math.inf
        # (2) the candidates d <= p in index order.  Unconditional stores when
        # many pass (a branch taken by ~1.75 k / N of the units mispredicts),
        # a branch when few do
        c = 0
        if 32 * k >= N:
            for i in range(N):
                d = cand_dist[1, i]
                cand_dist[0, c] = d
                cand_unit[0, c] = i
                c += ti.cast(d <= p, ti.i32)
        else:
            for i in range(N):
                d = cand_dist[1, i]
                if d <= p:
                    cand_dist[0, c] = d
                    cand_unit[0, c] = i
                    c += 1
        if c < k:  # the estimate was too low: all units are candidates
            for i in range(N):
                cand_dist[0, i] = cand_dist[1, i]
                cand_unit[0, i] = i
            c = N
        # (3) partial quicksort by (d, i) (iterative: no recursion in ti.func):
        # ranges that start at or beyond k are dropped, ranges of <= 16 keys are
        # left to the final insertion sort over [0, E), E covering every range
        # that reaches below k; keys past E all follow those before it
        E = k
        top = 1
        cand_unit[1, 0] = 0
        cand_unit[2, 0] = c - 1
        while top > 0:
            top -= 1
            lo = cand_unit[1, top]
            hi = cand_unit[2, top]
            if lo < k:
                if hi - lo < 16:
                    E = ti.max(E, hi + 1)
                else:
                    # median of three as the pivot, moved to hi
                    mid = (lo + hi) // 2
                    if _entry_after(cand_dist, cand_unit, lo, mid):
                        _swap(cand_dist, cand_unit, lo, mid)
                    if _entry_after(cand_dist, cand_unit, mid, hi):
                        _swap(cand_dist, cand_unit, mid, hi)
                        if _entry_after(cand_dist, cand_unit, lo, mid):
                            _swap(cand_dist, cand_unit, lo, mid)
                    _swap(cand_dist, cand_unit, mid, hi)
                    pd = cand_dist[0, hi]
                    pix = cand_unit[0, hi]
                    # Lomuto without a branch: [lo, st) < pivot <= [st, j]; after the
                    # swap, position st holds the key just read at j
                    st = lo
                    for j in range(lo, hi):
                        _swap(cand_dist, cand_unit, j, st)
                        st += _key_after(pd, pix, cand_dist[0, st], cand_unit[0, st])
                    _swap(cand_dist, cand_unit, st, hi)
                    cand_unit[1, top] = st + 1  # the right part below the left: left first
                    cand_unit[2, top] = hi
                    top += 1
                    cand_unit[1, top] = lo
                    cand_unit[2, top] = st - 1
                    top += 1
        # no `break` (miscompiles inside the serial step loop on Vulkan): a flag
        for j in range(1, ti.min(E, c)):
            d = cand_dist[0, j]
            i = cand_unit[0, j]
            q = j
            moving = True
            while moving:
                if _key_after(cand_dist[0, q - 1], cand_unit[0, q - 1], d, i):
                    cand_dist[0, q] = cand_dist[0, q - 1]
                    cand_unit[0, q] = cand_unit[0, q - 1]
                    q -= 1
                    moving = q > 0
                else:
                    moving = False
            cand_dist[0, q] = d
            cand_unit[0, q] = i
        return k

    @ti.func
    def k_nearest(w: ti.template(), v: ti.template(), cand_dist: ti.template(),
                  cand_unit: ti.template(), k: ti.i32) -> ti.i32:
        n = 0
        if ti.static(method == "insert"):
            n = by_insertion(w, v, cand_dist, cand_unit, k)
        elif ti.static(method == "quick"):
            n = by_quicksort(w, v, cand_dist, cand_unit, k)
        else:
            # insertion costs ~k^2 (1 + ln(N/k)) / 2 shifts, the other path ~0.42 N
            # more than the scan (both measured, ~1 ns each)
            kf = ti.cast(k, ti.f32)
            if kf * kf * (1.0 + ti.log(N / kf)) > 0.84 * N:
                n = by_quicksort(w, v, cand_dist, cand_unit, k)
            else:
                n = by_insertion(w, v, cand_dist, cand_unit, k)
        return n

    return k_nearest


def make_block_selection(n_units: int, block_size: int, k_max: int, ops: SimpleNamespace):
    """The parallel mode's selection: ``(select_block, merge_blocks)``, Taichi functions.

    Scratch ndarrays ``cand_dist`` (n_blocks + 1, k_max) f32 and ``cand_unit``
    (n_blocks + 1, k_max + 1) i32: row b < n_blocks the k nearest of block b's
    units, row n_blocks the merged k nearest of all; column k_max of
    ``cand_unit`` holds each row's fill count.

    ``select_block(w, v, cand_dist, cand_unit, b, k)`` fills row b (one thread
    per block); ``merge_blocks(cand_dist, cand_unit, k) -> n`` (one thread)
    merges the rows into row n_blocks and returns its count.
    """
    N = n_units
    n_blocks = (N + block_size - 1) // block_size

    @ti.func
    def select_block(w: ti.template(), v: ti.template(), cand_dist: ti.template(),
                     cand_unit: ti.template(), b: ti.i32, k: ti.i32):
        n = 0
        for i in range(b * block_size, ti.min((b + 1) * block_size, N)):
            n = insert_ranked(cand_dist, cand_unit, b, n, k, ops.sq_dist(v, w, i), i)
        cand_unit[b, k_max] = n

    @ti.func
    def merge_blocks(cand_dist: ti.template(), cand_unit: ti.template(), k: ti.i32) -> ti.i32:
        n = 0
        for b in range(n_blocks):  # blocks in index order: ties stay stable
            for m in range(cand_unit[b, k_max]):
                d = cand_dist[b, m]
                if n == k:
                    if d >= cand_dist[n_blocks, k - 1]:
                        break  # the rest of this sorted block is no better
                n = insert_ranked(cand_dist, cand_unit, n_blocks, n, k, d, cand_unit[b, m])
        cand_unit[n_blocks, k_max] = n
        return n

    return select_block, merge_blocks
