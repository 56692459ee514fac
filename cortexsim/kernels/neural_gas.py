"""Online neural gas with the competitive Hebbian rule, and batch neural gas.

Neural gas (Martinetz, Berkovich & Schulten 1993).  For stimulus v(t) rank
the units by distance, k_i = #{j : ||v - w_j|| < ||v - w_i||} (the nearest
has k = 0), and move every unit

    w_i <- w_i + eps(t) * exp(-k_i / lambda(t)) * (v - w_i).

Competitive Hebbian learning (Martinetz & Schulten 1994), the topology
representing network: connect the nearest unit i0 and the second nearest i1
(age t_i0i1 = 0), then age every edge of i0 by one and remove those of i0
older than T(t).  An edge therefore ages only when one of its endpoints wins.
The graph converges to the induced ("masked") Delaunay triangulation of the
data manifold.

Rank cut-off.  Only the K(t) nearest units are ranked, with

    K(t) = min(N, max(2, floor(lambda(t) * ln(1/tol)) + 1)),

so every unit left out has k >= K and an update factor exp(-k/lambda) < tol
relative to the winner's; all left-out units together miss at most
tol / (1 - exp(-1/lambda)) ~ tol * (lambda + 1/2) of the winner's step.
The default tol = 1e-4 neglects at most 1e-3 (lambda = 10) of it; with
lambda -> 0.01 the cut-off keeps the two nearest units (CHL needs them).

Edge state.  ``age`` is a dense symmetric (N, N) int32 matrix holding
age + 1 for an edge and 0 for none, so a zeroed matrix is the empty graph.
Ageing the winner's edges scans its row, O(N) per step like the distance scan.

Ties in distance keep the lower unit index first (numpy's stable argsort).

Selection of the K nearest (serial mode), a hybrid chosen per step:

* small K: insertion into a sorted buffer while scanning all N units.  About
  K (1 + ln(N/K)) units enter it, each shifting ~K/2 entries, so the cost
  grows like K^2 ln(N/K)/2 shifts on top of the O(N) scan.
* large K: (1) all N distances into a scratch row, and the r-th nearest of
  every 8th unit (r ~ K/8 + 2.5 sd + 2), an estimate p of the K-th distance
  from above; (2) the units with d <= p (~1.75 K) compacted in index order
  (if fewer than K, all N: rare, still exact); (3) a partial quicksort of
  them by the key (distance, index), then one insertion sort over the
  leading small ranges, which leaves the K smallest keys sorted.
  The key order is numpy's stable order, so both paths select the same.

The large-K path is taken when K^2 (1 + ln(N/K)) / 2 > 0.42 N, i.e. when the
insertion shifts would cost more than the extra O(N) passes.  Measured on
2 shared CPU cores (N = 1,000, D = 3, clustered data, us per step, insertion
vs large-K path): K = 93 15.5 vs 6.2; K = 47 7.5 vs 4.1; K = 28 4.6 vs 3.3;
K = 15 2.9 vs 2.7; K = 12 2.6 vs 2.6; K = 10 2.4 vs 2.5 (the distance scan
alone: 1.9).  At N = 100,000, K = 93 both cost ~185, and the rule keeps the
insertion there.  Tried and slower: a max-heap of K (14.3 at K = 93, 10 %
slower at small K), a bucket (counting) sort of the candidates, quickselect
followed by a full insertion sort (6.9 at K = 93).

Per-step arrays (computed by the models from the schedules):
``pf`` (T, 3) float32: 1/lambda, eps, T (edge lifetime);
``pi`` (T, 3) int32: K on input; nearest and second nearest unit on output.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import math
from functools import lru_cache

import numpy as np
import taichi as ti


def ranks_needed(lam, tol: float, n_units: int) -> np.ndarray:
    """K(t) = min(N, max(2, floor(lambda ln(1/tol)) + 1)) for each lambda (int32)."""
    lam = np.asarray(lam, np.float64)
    k = np.floor(lam * math.log(1.0 / tol)) + 1
    return np.clip(k, min(2, n_units), n_units).astype(np.int32)


def max_ranks(lam_max: float, tol: float, n_units: int) -> int:
    """The buffer size a kernel needs for lambda up to ``lam_max``."""
    return int(ranks_needed([lam_max], tol, n_units)[0])


@ti.func
def insert_ranked(sd: ti.template(), si: ti.template(), row: ti.i32, n: ti.i32, K: ti.i32,
           d: ti.f32, i: ti.i32) -> ti.i32:
    """Insert (d, i) into the ascending buffer row of n <= K entries; returns the new n.

    Strict comparisons keep earlier (lower-index) entries first on ties.
    """
    nn = n
    take = 1
    if n == K:
        if d >= sd[row, K - 1]:
            take = 0
    if take == 1:
        p = n
        if n == K:
            p = K - 1  # the old K-th entry drops out
        else:
            nn = n + 1
        # no `break` here: it miscompiled inside the serial step loop on Vulkan
        moving = p > 0
        while moving:
            if sd[row, p - 1] > d:
                sd[row, p] = sd[row, p - 1]
                si[row, p] = si[row, p - 1]
                p -= 1
                moving = p > 0
            else:
                moving = False
        sd[row, p] = d
        si[row, p] = i
    return nn


class NeuralGasKernel:
    """Compiled neural-gas (+ optional CHL) kernels for N units in D dimensions.

    Use :func:`make_neural_gas_kernel`, which caches instances.
    """

    def __init__(self, n_units: int, dim: int, periods: tuple, mode: str, k_max: int,
                 chl: bool, block: int, unroll: int = 8, select: str = "auto"):
        from .geometry import make_wrap_diff, make_wrap_value

        N, D, KM = n_units, dim, k_max
        self.n_units, self.dim, self.periods, self.mode = N, D, periods, mode
        self.k_max, self.chl, self.unroll = KM, chl, unroll
        # "auto": the hybrid of the module docstring; "insert" / "quick": one path
        # for every K (tests compare them; benchmarks time them)
        if select not in ("auto", "insert", "quick"):
            raise ValueError(f"select must be auto, insert or quick, got {select!r}")
        self.select = select
        # parallel mode: blocks of BS units each select their own K nearest
        BS = block
        NB = (N + BS - 1) // BS
        self.n_blocks = NB
        U = unroll
        wrap_diff = make_wrap_diff(periods)
        wrap_value = make_wrap_value(periods)

        @ti.func
        def dist2(w: ti.template(), x: ti.template(), t: ti.i32, i: ti.i32) -> ti.f32:
            d = 0.0
            for k in ti.static(range(D)):
                e = wrap_diff(x[t, k], w[i, k], k)
                d += e * e
            return d

        @ti.func
        def dist2_reg(w: ti.template(), xv: ti.template(), i: ti.i32) -> ti.f32:
            """dist2 with the stimulus already in registers (xv), hoisted out of the unit loop."""
            d = 0.0
            for k in ti.static(range(D)):
                e = wrap_diff(xv[k], w[i, k], k)
                d += e * e
            return d

        @ti.func
        def move(w: ti.template(), x: ti.template(), t: ti.i32, j: ti.i32, c: ti.f32):
            for k in ti.static(range(D)):
                w[j, k] = wrap_value(w[j, k] + c * wrap_diff(x[t, k], w[j, k], k), k)

        @ti.func
        def connect(age: ti.template(), i0: ti.i32, i1: ti.i32):
            if i0 != i1:
                age[i0, i1] = 1
                age[i1, i0] = 1

        @ti.func
        def age_edge(age: ti.template(), i0: ti.i32, j: ti.i32, life: ti.f32):
            a = age[i0, j]
            if a > 0:
                a += 1
                if ti.cast(a - 1, ti.f32) > life:
                    a = 0
                age[i0, j] = a
                age[j, i0] = a

        @ti.func
        def consider(sd: ti.template(), si: ti.template(), n: ti.i32, K: ti.i32, thr: ti.f32,
                     d: ti.f32, i: ti.i32):
            """Rank unit i (distance d) if it beats the running K-th best ``thr``."""
            nn = n
            tt = thr
            if d < thr or n < K:
                nn = insert_ranked(sd, si, 0, n, K, d, i)
                if nn == K:
                    tt = sd[0, K - 1]
            return nn, tt

        @ti.func
        def key_gt(da: ti.f32, ia: ti.i32, db: ti.f32, ib: ti.i32) -> ti.i32:
            """(da, ia) after (db, ib) in the order by distance, then unit index."""
            return ti.cast((da > db) | ((da == db) & (ia > ib)), ti.i32)

        @ti.func
        def swap(sd: ti.template(), si: ti.template(), a: ti.i32, b: ti.i32):
            d = sd[0, a]
            i = si[0, a]
            sd[0, a] = sd[0, b]
            si[0, a] = si[0, b]
            sd[0, b] = d
            si[0, b] = i

        @ti.func
        def select_insert(w: ti.template(), xv: ti.template(), sd: ti.template(), si: ti.template(),
                          K: ti.i32) -> ti.i32:
            """The K nearest by insertion while scanning (row 0 of sd/si); returns their count."""
            n = 0
            thr = ti.math.inf  # the K-th smallest distance so far: most units fail this test
            # distances 8 units at a time (independent, so they overlap in the
            # pipeline), then the rarely-passed threshold test for each
            # (measured 5 % faster than one at a time)
            for ii in range(N // 8):
                dv = ti.Vector([dist2_reg(w, xv, ii * 8 + u) for u in ti.static(range(8))])
                for u in ti.static(range(8)):
                    n, thr = consider(sd, si, n, K, thr, dv[u], ii * 8 + u)
            for i in range(N - N % 8, N):
                n, thr = consider(sd, si, n, K, thr, dist2_reg(w, xv, i), i)
            return n

        @ti.func
        def select_quick(w: ti.template(), xv: ti.template(), sd: ti.template(), si: ti.template(),
                         K: ti.i32) -> ti.i32:
            """The K nearest by threshold, compaction and partial quicksort (module docstring).

            Scratch: sd row 1 all N distances; sd/si row 0 first the sample's
            buffer, then the candidates and the result; si rows 1, 2 the
            quicksort's stack of ranges (at most one per pivot, so <= N + 1).
            """
            # (1) distances, and the r-th nearest of units 0, 8, 16, ...: among the
            # K nearest of all there are ~K/8 (sd ~sqrt(K/8)) of them, so with this
            # margin at least K units lie within p except in ~1 % of the steps
            r = K // 8 + ti.cast(2.5 * ti.sqrt(ti.cast(K, ti.f32) / 8.0), ti.i32) + 2
            m = 0
            p = ti.math.inf
            for ii in range(N // 8):
                dv = ti.Vector([dist2_reg(w, xv, ii * 8 + u) for u in ti.static(range(8))])
                for u in ti.static(range(8)):
                    sd[1, ii * 8 + u] = dv[u]
                m, p = consider(sd, si, m, r, p, dv[0], ii * 8)
            for i in range(N - N % 8, N):
                sd[1, i] = dist2_reg(w, xv, i)
            if m < r:  # fewer than r sampled units: no estimate
                p = ti.math.inf
            # (2) the candidates d <= p in index order.  Unconditional stores when
            # many pass (a branch taken by ~1.75 K / N of the units mispredicts:
            # 10 % slower at N = 1,000, K = 93), a branch when few do (N = 100,000)
            c = 0
            if 32 * K >= N:
                for i in range(N):
                    d = sd[1, i]
                    sd[0, c] = d
                    si[0, c] = i
                    c += ti.cast(d <= p, ti.i32)
            else:
                for i in range(N):
                    d = sd[1, i]
                    if d <= p:
                        sd[0, c] = d
                        si[0, c] = i
                        c += 1
            if c < K:  # the estimate was too low: all units are candidates
                for i in range(N):
                    sd[0, i] = sd[1, i]
                    si[0, i] = i
                c = N
            # (3) partial quicksort by (d, i) (iterative: no recursion in ti.func):
            # ranges that start at or beyond K are dropped, ranges of <= 16 keys are
            # left to the final insertion sort over [0, E), E covering every range
            # that reaches below K; keys past E all follow those before it
            E = K
            top = 1
            si[1, 0] = 0
            si[2, 0] = c - 1
            while top > 0:
                top -= 1
                lo = si[1, top]
                hi = si[2, top]
                if lo < K:
                    if hi - lo < 16:
                        E = ti.max(E, hi + 1)
                    else:
                        # median of three as the pivot, moved to hi
                        mid = (lo + hi) // 2
                        if key_gt(sd[0, lo], si[0, lo], sd[0, mid], si[0, mid]):
                            swap(sd, si, lo, mid)
                        if key_gt(sd[0, mid], si[0, mid], sd[0, hi], si[0, hi]):
                            swap(sd, si, mid, hi)
                            if key_gt(sd[0, lo], si[0, lo], sd[0, mid], si[0, mid]):
                                swap(sd, si, lo, mid)
                        swap(sd, si, mid, hi)
                        pd = sd[0, hi]
                        pix = si[0, hi]
                        # Lomuto without a branch: [lo, st) < pivot <= [st, j]; after the
                        # swap, position st holds the key just read at j
                        st = lo
                        for j in range(lo, hi):
                            swap(sd, si, j, st)
                            st += key_gt(pd, pix, sd[0, st], si[0, st])
                        swap(sd, si, st, hi)
                        si[1, top] = st + 1  # the right part below the left: left first
                        si[2, top] = hi
                        top += 1
                        si[1, top] = lo
                        si[2, top] = st - 1
                        top += 1
            # no `break` (miscompiles inside the serial step loop on Vulkan): a flag
            for j in range(1, ti.min(E, c)):
                d = sd[0, j]
                i = si[0, j]
                q = j
                moving = True
                while moving:
                    if key_gt(sd[0, q - 1], si[0, q - 1], d, i):
                        sd[0, q] = sd[0, q - 1]
                        si[0, q] = si[0, q - 1]
                        q -= 1
                        moving = q > 0
                    else:
                        moving = False
                sd[0, q] = d
                si[0, q] = i
            return K

        @ti.kernel
        def train_serial(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         pf: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         pi: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         age: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         sd: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         si: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         t0: ti.i32, t1: ti.i32):
            ti.loop_config(serialize=True)
            for t in range(t0, t1):
                K = pi[t, 0]
                # the stimulus in registers: the buffer writes below would otherwise
                # make the compiler reload x[t, :] for every unit (measured ~25 %)
                xv = ti.Vector([x[t, k] for k in ti.static(range(D))])
                n = 0
                if ti.static(select == "insert"):
                    n = select_insert(w, xv, sd, si, K)
                elif ti.static(select == "quick"):
                    n = select_quick(w, xv, sd, si, K)
                else:
                    # insertion costs ~K^2 (1 + ln(N/K)) / 2 shifts, the other path ~0.42 N
                    # more than the scan (both measured, ~1 ns each; module docstring)
                    kf = ti.cast(K, ti.f32)
                    if kf * kf * (1.0 + ti.log(N / kf)) > 0.84 * N:
                        n = select_quick(w, xv, sd, si, K)
                    else:
                        n = select_insert(w, xv, sd, si, K)
                inv_lam = pf[t, 0]
                eps = pf[t, 1]
                for r in range(n):
                    move(w, x, t, si[0, r], eps * ti.exp(-ti.cast(r, ti.f32) * inv_lam))
                i0 = si[0, 0]
                i1 = i0
                if n > 1:
                    i1 = si[0, 1]
                pi[t, 1] = i0
                pi[t, 2] = i1
                if ti.static(chl):
                    connect(age, i0, i1)
                    for j in range(N):
                        age_edge(age, i0, j, pf[t, 2])

        @ti.kernel
        def train_parallel(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           pf: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           pi: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           age: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           sd: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           si: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           t0: ti.i32, count: ti.i32):
            # rows 0..NB-1 of sd/si: per-block selections; row NB: the merged one;
            # column KM of si holds each row's fill count.
            for u in ti.static(range(U)):
                for b in range(NB):
                    if u < count:
                        t = t0 + u
                        K = pi[t, 0]
                        n = 0
                        for i in range(b * BS, ti.min(b * BS + BS, N)):
                            n = insert_ranked(sd, si, b, n, K, dist2(w, x, t, i), i)
                        si[b, KM] = n
                ti.loop_config(serialize=True)
                for _ in range(1):
                    if u < count:
                        t = t0 + u
                        K = pi[t, 0]
                        n = 0
                        for b in range(NB):  # blocks in index order: ties stay stable
                            for m in range(si[b, KM]):
                                d = sd[b, m]
                                if n == K:
                                    if d >= sd[NB, K - 1]:
                                        break  # the rest of this sorted block is no better
                                n = insert_ranked(sd, si, NB, n, K, d, si[b, m])
                        si[NB, KM] = n
                        i0 = si[NB, 0]
                        i1 = i0
                        if n > 1:
                            i1 = si[NB, 1]
                        pi[t, 1] = i0
                        pi[t, 2] = i1
                        if ti.static(chl):
                            connect(age, i0, i1)
                for r in range(KM):
                    if u < count:
                        if r < si[NB, KM]:
                            t = t0 + u
                            move(w, x, t, si[NB, r], pf[t, 1] * ti.exp(-ti.cast(r, ti.f32) * pf[t, 0]))
                if ti.static(chl):
                    for j in range(N):
                        if u < count:
                            t = t0 + u
                            age_edge(age, pi[t, 1], j, pf[t, 2])

        self._train_serial = train_serial
        self._train_parallel = train_parallel

    def _scratch(self):
        # Allocated per call, never cached: a re-initialised Taichi (another arch)
        # invalidates ndarrays, while this cached object outlives it.
        if self.mode == "serial":  # rows of select_quick (the insertion uses row 0)
            return (ti.ndarray(ti.f32, shape=(2, self.n_units)),
                    ti.ndarray(ti.i32, shape=(3, self.n_units + 1)))
        rows = self.n_blocks + 1
        return (ti.ndarray(ti.f32, shape=(rows, self.k_max)),
                ti.ndarray(ti.i32, shape=(rows, self.k_max + 1)))

    def train(self, w, x, pf, pi, age, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 on ``w`` (Taichi ndarray (N, D)).

        ``x`` (T, D) stimuli, ``pf`` and ``pi`` the per-step arrays of the module
        docstring (``pi[:, 0]`` must not exceed ``k_max``), ``age`` the (N, N) edge
        matrix (ignored, may be None, without CHL).
        """
        if t1 <= t0:
            return
        if age is None:
            age = ti.ndarray(ti.i32, shape=(1, 1))
        sd, si = self._scratch()
        if self.mode == "serial":
            self._train_serial(w, x, pf, pi, age, sd, si, t0, t1)
            return
        for t in range(t0, t1, self.unroll):
            self._train_parallel(w, x, pf, pi, age, sd, si, t, min(self.unroll, t1 - t))


@lru_cache(maxsize=64)
def make_neural_gas_kernel(n_units: int, dim: int, periods: tuple, mode: str, k_max: int,
                           chl: bool = False, select: str = "auto") -> NeuralGasKernel:
    """A cached :class:`NeuralGasKernel` for this structure (compiled on first use).

    ``k_max`` bounds K(t) (see :func:`max_ranks`); ``chl`` adds the competitive
    Hebbian rule.  In parallel mode each block holds at least 4 K_max units, so
    the serial merge sees few candidates per block.  ``select`` (serial mode):
    ``"auto"`` the hybrid selection of the module docstring, ``"insert"`` or
    ``"quick"`` one of its two paths for every K (for tests and timings).
    """
    if n_units < 1 or dim < 1:
        raise ValueError("n_units and dim must be >= 1")
    if not 1 <= k_max <= n_units:
        raise ValueError(f"k_max must be in [1, n_units], got {k_max}")
    if mode not in ("serial", "parallel"):
        raise ValueError(f"mode must be serial or parallel, got {mode!r}")
    block = max(64, 4 * k_max)
    return NeuralGasKernel(n_units, dim, tuple(periods), mode, k_max, chl, block, select=select)


# ----------------------------------------------------------------- batch NG
@lru_cache(maxsize=32)
def _batch_kernel(n_units: int, dim: int, k_max: int):
    N, D = n_units, dim

    @ti.kernel
    def accumulate(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   num: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   den: ti.types.ndarray(dtype=ti.f32, ndim=1),
                   sd: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   si: ti.types.ndarray(dtype=ti.i32, ndim=2),
                   inv_lam: ti.f32, K: ti.i32):
        for m in range(x.shape[0]):  # parallel over samples; row m of the scratch
            n = 0
            for i in range(N):
                d = 0.0
                for k in ti.static(range(D)):
                    e = x[m, k] - w[i, k]
                    d += e * e
                n = insert_ranked(sd, si, m, n, K, d, i)
            for r in range(n):
                h = ti.exp(-ti.cast(r, ti.f32) * inv_lam)
                j = si[m, r]
                ti.atomic_add(den[j], h)
                for k in ti.static(range(D)):
                    ti.atomic_add(num[j, k], h * x[m, k])

    return accumulate


def batch_neural_gas_epoch(w: np.ndarray, x: np.ndarray, lam: float, tol: float = 1e-4,
                           chunk: int = 8192) -> np.ndarray:
    """One epoch of batch neural gas (Cottrell, Hammer, Hasenfuss & Villmann 2006):

        w_i = sum_m h(k_im) v_m / sum_m h(k_im),   h(k) = exp(-k / lambda),

    with k_im the rank of unit i for sample m (the same K-nearest cut-off as
    the online kernel).  Units that no sample ranks within the cut-off keep
    their weights.  Returns the new (N, D) float32 weights.
    """
    w = np.ascontiguousarray(w, np.float32)
    x = np.ascontiguousarray(x, np.float32)
    n_units, dim = w.shape
    K = max_ranks(lam, tol, n_units)
    kern = _batch_kernel(n_units, dim, K)
    num = np.zeros((n_units, dim), np.float32)
    den = np.zeros(n_units, np.float32)
    rows = min(chunk, x.shape[0])
    sd = np.zeros((rows, K), np.float32)
    si = np.zeros((rows, K), np.int32)
    # float32 atomics: accumulate chunk by chunk into float64 to keep sums exact enough
    num64 = np.zeros((n_units, dim))
    den64 = np.zeros(n_units)
    for m0 in range(0, x.shape[0], rows):
        part = x[m0:m0 + rows]
        num[:] = 0
        den[:] = 0
        kern(w, part, num, den, sd, si, float(1.0 / lam), K)
        num64 += num
        den64 += den
    out = w.astype(np.float64)
    ok = den64 > 0
    out[ok] = num64[ok] / den64[ok, None]
    return out.astype(np.float32)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_neural_gas_kernel.cache_clear)
_on_reinit(_batch_kernel.cache_clear)
