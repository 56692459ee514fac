"""The online neural-gas step of :mod:`.neural_gas` on two CPU threads, exact.

The rule of the serial kernel (Martinetz, Berkovich & Schulten 1993):

    k_i = rank of unit i by ||v(t) - w_i|| (ties: the lower index first),
    w_i += eps(t) exp(-k_i / lambda(t)) (v(t) - w_i)   for the K(t) nearest units,

with the units split in two halves (:mod:`.two_core`).  Step t: each thread
ranks the K nearest of its own half into its buffer and publishes it; the
two sorted lists merge into the K nearest of all (by distance, then index:
the serial order), and each thread moves the units of its half among them.
Stimulus t+1 sees the weights after stimulus t, the distances are the serial
kernel's, and every unit gets the serial factor, so winners and weights equal
the serial kernel's bit for bit (``tests/test_ng_two_core.py``).

Each half ranks by insertion (:func:`.select.insert_ranked`), the serial
kernel's path for small K; the steps whose K the serial kernel would rank by
its threshold + quicksort path (large K, early in annealing) run there
instead (:meth:`TwoCoreNeuralGasKernel.dual_steps`).  The competitive
Hebbian rule is not done here: a topology representing network runs serial.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import numpy as np
import taichi as ti

from .blocks import make_blocks
from .select import insert_ranked
from .two_core import (MAX_SLOW, SLOTS, SLOW_SPINS, WAIT_SPINS, claim_role, exchange_buffers, half_bounds,
                       launch_report, leave_if_asked, other_pair, publish, reset_counters)


def insertion_pays(k: np.ndarray, n_units: int) -> np.ndarray:
    """Where the serial kernel ranks by insertion (``select.make_k_nearest``, method "auto"):
    K^2 (1 + ln(N/K)) / 2 <= 0.42 N."""
    k = np.asarray(k, np.float64)
    return k * k * (1.0 + np.log(n_units / np.maximum(k, 1.0))) / 2.0 <= 0.42 * n_units


class TwoCoreNeuralGasKernel:
    """Online neural-gas steps of N units in D dimensions on two threads (no CHL).

    Units [0, N // 2) belong to thread 0, the others to thread 1.  ``train`` takes
    the arguments of :meth:`cortexsim.kernels.neural_gas.NeuralGasKernel.train`.
    """

    def __init__(self, n_units: int, dim: int, periods: tuple, k_max: int):
        N, D = n_units, dim
        self.n_units, self.k_max = N, k_max
        ops = make_blocks(periods)
        sq_dist = ops.sq_dist
        split = N // 2

        @ti.func
        def rank_half(w: ti.template(), v: ti.template(), buf_dist: ti.template(), buf_unit: ti.template(),
                      row: ti.i32, half: ti.i32, k: ti.i32) -> ti.i32:
            """The k nearest of ``half``'s units into buffer ``row``, nearest first; their count."""
            lo, hi = half_bounds(split, N, half)
            n = 0
            kth = ti.math.inf
            for ii in range((hi - lo) // 8):  # 8 independent distances at a time, as the serial scan
                b = lo + ii * 8
                dv = ti.Vector([sq_dist(v, w, b + u) for u in ti.static(range(8))])
                for u in ti.static(range(8)):
                    if dv[u] < kth or n < k:
                        n = insert_ranked(buf_dist, buf_unit, row, n, k, dv[u], b + u)
                        if n == k:
                            kth = buf_dist[row, k - 1]
            for i in range(hi - (hi - lo) % 8, hi):
                d = sq_dist(v, w, i)
                if d < kth or n < k:
                    n = insert_ranked(buf_dist, buf_unit, row, n, k, d, i)
                    if n == k:
                        kth = buf_dist[row, k - 1]
            return n

        @ti.func
        def merge_and_move(w: ti.template(), v: ti.template(), buf_dist: ti.template(), buf_unit: ti.template(),
                           merged: ti.template(), r0: ti.i32, n0: ti.i32, r1: ti.i32, n1: ti.i32, k: ti.i32,
                           eps: ti.f32, inv_lam: ti.f32, role: ti.i32, both: ti.i32):
            """Merge the two sorted halves into ranks 0 .. k-1 and move the units of ``role``'s half
            (``both``: every unit); the merged units in merged[role, :], their count returned."""
            lo, hi = half_bounds(split, N, role)
            a = 0
            b = 0
            r = 0
            while r < k and (a < n0 or b < n1):
                take0 = 0
                if b >= n1:
                    take0 = 1
                elif a < n0:
                    # half 0 holds the lower indices: on equal distances its unit ranks first
                    if buf_dist[r0, a] <= buf_dist[r1, b]:
                        take0 = 1
                u = 0
                if take0 == 1:
                    u = buf_unit[r0, a]
                    a += 1
                else:
                    u = buf_unit[r1, b]
                    b += 1
                merged[role, r] = u
                if both == 1 or (u >= lo and u < hi):
                    ops.move_toward(w, u, v, eps * ti.exp(-ti.cast(r, ti.f32) * inv_lam))
                r += 1
            return r

        @ti.kernel
        def train_two(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      schedule: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      k_and_winners: ti.types.ndarray(dtype=ti.i32, ndim=2),
                      buf_dist: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      buf_unit: ti.types.ndarray(dtype=ti.i32, ndim=2),
                      buf_n: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      merged: ti.types.ndarray(dtype=ti.i32, ndim=2),
                      sync: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      pair_min: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      pair_unit: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      slots: ti.i32, wait_spins: ti.i32, slow_spins: ti.i32, max_slow: ti.i32,
                      t0: ti.i32, t1: ti.i32):
            reset_counters(sync)
            for _ in range(slots):
                role, alone = claim_role(sync, wait_spins)
                if role <= 1:
                    for t in range(t0, t1):
                        s = t - t0
                        v = ops.stimulus(x, t, D)
                        k = k_and_winners[t, 0]
                        # half h's buffer of this step: row 2 h + s % 2 (the two-slot rule of two_core.publish)
                        r0 = s % 2
                        r1 = 2 + s % 2
                        # Two passes, one call site of rank_half (each call site is compiled anew:
                        # four of them took ~80 s): pass 0 ranks this thread's half (half 0 when
                        # alone), pass 1 publishes it and waits for the other's, or ranks the
                        # other half itself when alone or when the other thread has left.
                        for ph in range(2):
                            half = role
                            go = 1
                            if ph == 0:
                                if alone == 1:
                                    half = 0
                            elif alone == 1:
                                half = 1
                            else:
                                publish(sync, pair_min, pair_unit, role, s, 0.0, buf_n[2 * role + s % 2])
                                got, _ob, _ou = other_pair(sync, pair_min, pair_unit, role, s, slow_spins, max_slow)
                                go = 0
                                if got == 0:  # the other thread has left: its units are ours from step t on
                                    half = 1 - role
                                    go = 1
                                    alone = 1
                            if go == 1:
                                row = 2 * half + s % 2
                                buf_n[row] = rank_half(w, v, buf_dist, buf_unit, row, half, k)
                        n = merge_and_move(w, v, buf_dist, buf_unit, merged, r0, buf_n[r0], r1, buf_n[r1], k,
                                           schedule[t, 1], schedule[t, 0], role, alone)
                        if role == 0 or alone == 1:
                            k_and_winners[t, 1] = merged[role, 0]
                            k_and_winners[t, 2] = merged[role, 0]
                            if n > 1:
                                k_and_winners[t, 2] = merged[role, 1]
                        if alone == 0:
                            if leave_if_asked(sync, role, s) == 1:
                                break

        self._train = train_two
        self._buffers = None
        # how long to wait for a partner thread, and for its buffer (:mod:`.two_core`)
        self.wait_spins, self.slow_spins, self.max_slow = WAIT_SPINS, SLOW_SPINS, MAX_SLOW

    def dual_steps(self, k: np.ndarray) -> np.ndarray:
        """Which steps (their K) run here: those the serial kernel would rank by insertion."""
        return insertion_pays(k, self.n_units)

    def train(self, w, x, schedule, k_and_winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 (every K must be <= k_max)."""
        if t1 <= t0:
            return
        if self._buffers is None:
            K = max(1, self.k_max)
            self._buffers = (ti.ndarray(ti.f32, shape=(4, K)), ti.ndarray(ti.i32, shape=(4, K)),
                             ti.ndarray(ti.i32, shape=(4,)), ti.ndarray(ti.i32, shape=(2, K)), *exchange_buffers())
        self._train(w, x, schedule, k_and_winners, *self._buffers, SLOTS, self.wait_spins, self.slow_spins,
                    self.max_slow, t0, t1)

    def last_launch(self) -> dict:
        """How the last launch ran (:func:`.two_core.launch_report`)."""
        return launch_report(self._buffers[4].to_numpy())


def runs_of(flags: np.ndarray) -> list[tuple[int, int, bool]]:
    """(start, stop, flag) of each run of equal consecutive values of ``flags``."""
    flags = np.asarray(flags, bool)
    if flags.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(flags.astype(np.int8))) + 1
    starts = np.concatenate([[0], cuts])
    stops = np.concatenate([cuts, [flags.size]])
    return [(int(a), int(b), bool(flags[a])) for a, b in zip(starts, stops)]

