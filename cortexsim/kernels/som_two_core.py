"""The online Kohonen step of :mod:`.som` on two CPU threads, exact.

The same rule as the serial kernel (Schulten & Zeller eqs. [1], [7], [9]):

    s = argmin_j ||v(t) - w_j||                                          [1]
    w_j += eps(t) exp(-||j - s||^2 / 2 sigma(t)^2) (v(t) - w_j),  ||j - s|| <= truncate sigma   [7], [9]

with the sheet's rows split in two halves (:mod:`.two_core`): each thread scans
and updates only its own rows, and the two exchange one (min, unit) pair per
step.  Stimulus t+1 sees the weights after stimulus t; the winners and the
weights equal the serial kernel's bit for bit (the same distances, tie rule,
factorised Gaussian and move per unit; ``tests/test_som_two_core.py``).
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import taichi as ti

from .blocks import make_blocks, make_nearest_in_range
from .columns import WorkingColumns, make_column_copies, no_copy
from .sheet_lattice import disc_half_width, make_truncated_window
from .som_candidates import BLOCKS, PARTS, make_candidate_steps, recheck_share
from .two_core import (MAX_SLOW, SLOTS, SLOW_SPINS, WAIT_SPINS, claim_role, exchange_buffers, half_bounds,
                       launch_report, leave_if_asked, lower_pair, other_pair, publish, reset_counters)

MAX_BLOCK = max(BLOCKS)


class TwoCoreSomKernel:
    """Online steps of an H x W sheet (rectangular, Gaussian, Euclidean) on two threads.

    Arguments as :class:`cortexsim.kernels.som.SomKernel` (``columns``: resolved, a bool).  Rows [0, H // 2)
    belong to thread 0, the others to thread 1.
    """

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                 truncate: float, n_match: int | None = None, search_ahead: bool = True,
                 columns: bool = True):
        H, W, D = height, width, dim
        M = dim if n_match is None else n_match
        self.height, self.width = H, W
        trunc = float(truncate)
        # both threads work on one column copy of the weights (:mod:`.columns`), each on its rows
        self._columns = WorkingColumns(H * W, D) if columns else None
        ops = make_blocks(periods, columns=self._columns)
        load_columns, store_columns = make_column_copies(self._columns) if columns else (no_copy, no_copy)
        nearest = make_nearest_in_range(ops.sq_dist)
        step_window = make_truncated_window(height, width, torus, trunc)
        split = H // 2  # first row of thread 1

        @ti.func
        def rows_of(role: ti.i32):
            lo = 0
            hi = split
            if role == 1:
                lo = split
                hi = H
            return lo, hi

        @ti.func
        def scan_rows(w: ti.template(), x: ti.template(), t: ti.i32, role: ti.i32):
            lo, hi = rows_of(role)
            return nearest(w, ops.stimulus(x, t, M), lo * W, hi * W)

        steps = make_candidate_steps(H, W, D, M, ops, torus, trunc, step_window, search_ahead, chunks=columns)
        P = steps.parts
        self.recheck_share = recheck_share(H * W) if search_ahead else 0.0
        H_LEN = 2 * (W + 1)  # h_col: one table of W + 1 per thread

        @ti.func
        def update_rows(w: ti.template(), x: ti.template(), sigma: ti.template(), eps: ti.template(),
                        h_col: ti.template(), t: ti.i32, s: ti.i32, role: ti.i32):
            """Eq. [7] on this thread's rows: the serial kernel's loop, other rows skipped."""
            lo, hi = rows_of(role)
            v = ops.stimulus(x, t, D)
            cut2, inv, sy, sx, ylo, yhi, xlo, xhi = step_window(sigma[t], s)
            c_base = role * (W + 1)
            for dx in range(xlo, xhi):
                h_col[c_base + dx - xlo] = eps[t] * ti.exp(ti.cast(dx * dx, ti.f32) * inv)
            for dy in range(ylo, yhi):
                yy = sy + dy
                if ti.static(torus):
                    yy = (yy + H) % H
                rem = cut2 - ti.cast(dy * dy, ti.f32)
                if yy >= lo and yy < hi and rem >= 0.0:
                    hy = ti.exp(ti.cast(dy * dy, ti.f32) * inv)
                    m = disc_half_width(rem)
                    steps.move_row(w, v, hy, h_col, H_LEN, c_base, yy * W, sx, xlo, ti.max(xlo, -m),
                                   ti.min(xhi, m + 1))

        @ti.func
        def parts_of(role: ti.i32):
            return half_bounds(P // 2, P, role)

        @ti.func
        def replay(w: ti.template(), x: ti.template(), sigma: ti.template(), eps: ti.template(),
                   winners: ti.template(), h_row1: ti.template(), h_col1: ti.template(), cd: ti.template(),
                   ci: ti.template(), stamp: ti.template(), moved: ti.template(), t: ti.i32, L: ti.i32,
                   epoch: ti.i32):
            """Phase 2 of a search-ahead block (:mod:`.som_candidates`), on one thread."""
            n_moved = 0
            for b in range(L):
                s = steps.winner(w, ops.stimulus(x, t + b, M), b, 0, cd, ci, stamp, moved, n_moved, epoch)
                winners[t + b] = s
                n_moved = steps.update(w, x, sigma, eps, t + b, s, h_row1, h_col1, stamp, moved,
                                       n_moved, epoch, 1)

        @ti.kernel
        def train_two(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      h_col: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      sync: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      pair_min: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      pair_unit: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      h_row1: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      h_col1: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      cd: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      ci: ti.types.ndarray(dtype=ti.i32, ndim=2),
                      stamp: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      moved: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      epochs: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      slots: ti.i32, wait_spins: ti.i32, slow_spins: ti.i32, max_slow: ti.i32,
                      share: ti.f32, t0: ti.i32, t1: ti.i32):
            load_columns(w)
            reset_counters(sync)
            for _ in range(slots):
                role, alone = claim_role(sync, wait_spins)
                if role <= 1:
                    t = t0
                    k = 0  # exchanges of this launch
                    epoch = epochs[0]
                    while t < t1:
                        L = 1
                        kind = -1
                        is_block = 0
                        if ti.static(search_ahead):
                            if share > 0.0:
                                L, kind = steps.plan(sigma, t, t1, share)
                            if kind >= 0:
                                # a search-ahead block: each thread searches its half of the parts, one
                                # replays; one call site of the search (each inlined copy costs compile time)
                                is_block = 1
                                epoch += 1
                                p_lo = 0
                                p_hi = P
                                if alone == 0:
                                    p_lo, p_hi = parts_of(role)
                                pending = 1
                                while pending == 1:
                                    steps.search(w, x, cd, ci, t, kind, p_lo, p_hi)
                                    pending = 0
                                    if alone == 0:
                                        publish(sync, pair_min, pair_unit, role, k, 0.0, 0)
                                        got, ob, ou = other_pair(sync, pair_min, pair_unit, role, k, slow_spins,
                                                                 max_slow)
                                        k += 1
                                        if got == 0:  # the other thread has left: its parts are ours
                                            p_lo, p_hi = parts_of(1 - role)
                                            alone = 1
                                            pending = 1
                                if role == 0 or alone == 1:
                                    replay(w, x, sigma, eps, winners, h_row1, h_col1, cd, ci, stamp, moved,
                                           t, L, epoch)
                                if alone == 0:
                                    # the next block's search reads the replayed weights; the wait is the replay's
                                    publish(sync, pair_min, pair_unit, role, k, 0.0, 0)
                                    got, ob, ou = other_pair(sync, pair_min, pair_unit, role, k, slow_spins * L,
                                                             max_slow)
                                    if leave_if_asked(sync, role, k) == 1:
                                        break
                                    k += 1
                        if is_block == 0:
                            s = 0
                            if alone == 1:  # both halves here, in the same arithmetic
                                b0, u0 = scan_rows(w, x, t, 0)
                                b1, u1 = scan_rows(w, x, t, 1)
                                bs, s = lower_pair(b0, u0, b1, u1)
                            else:
                                best, unit = scan_rows(w, x, t, role)
                                publish(sync, pair_min, pair_unit, role, k, best, unit)
                                got, ob, ou = other_pair(sync, pair_min, pair_unit, role, k, slow_spins, max_slow)
                                if got == 0:  # the other thread has left: its rows are ours from step t on
                                    ob, ou = scan_rows(w, x, t, 1 - role)
                                    alone = 1
                                bs, s = lower_pair(best, unit, ob, ou)
                            if role == 0 or alone == 1:
                                winners[t] = s
                            if alone == 1:
                                update_rows(w, x, sigma, eps, h_col, t, s, 0)
                                update_rows(w, x, sigma, eps, h_col, t, s, 1)
                            else:
                                update_rows(w, x, sigma, eps, h_col, t, s, role)
                                if leave_if_asked(sync, role, k) == 1:
                                    break
                                k += 1
                        t += L
                    ti.atomic_max(epochs[0], epoch)  # both may write; the later blocks count
            store_columns(w)

        self._train = train_two
        self._buffers = None
        # how long to wait for a partner thread, and for its pair (:mod:`.two_core`)
        self.wait_spins, self.slow_spins, self.max_slow = WAIT_SPINS, SLOW_SPINS, MAX_SLOW

    def train(self, w, x, sigma, eps, winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 (arguments as :meth:`cortexsim.kernels.som.SomKernel.train`)."""
        if t1 <= t0:
            return
        if self._buffers is None:
            n = self.height * self.width
            stamp = ti.ndarray(ti.i32, shape=(n,))
            stamp.fill(-1)
            epochs = ti.ndarray(ti.i32, shape=(1,))
            epochs.fill(0)
            if self._columns is not None:
                self._columns.allocate()
            self._buffers = (ti.ndarray(ti.f32, shape=(2 * (self.width + 1),)), *exchange_buffers(),
                             ti.ndarray(ti.f32, shape=(self.height + 1,)), ti.ndarray(ti.f32, shape=(self.width + 1,)),
                             ti.ndarray(ti.f32, shape=(MAX_BLOCK, PARTS)),
                             ti.ndarray(ti.i32, shape=(MAX_BLOCK, PARTS)), stamp,
                             ti.ndarray(ti.i32, shape=(n,)), epochs)
        self._train(w, x, sigma, eps, winners, *self._buffers, SLOTS, self.wait_spins, self.slow_spins,
                    self.max_slow, self.recheck_share, t0, t1)

    def blocks_run(self) -> int:
        """Search-ahead blocks run so far (for tests and benchmarks)."""
        return 0 if self._buffers is None else int(self._buffers[-1].to_numpy()[0])

    def last_launch(self) -> dict:
        """How the last launch ran: steps each thread published, the step from which one
        thread ran alone (None: never), and the slow waits (for tests and benchmarks)."""
        return launch_report(self._buffers[1].to_numpy())
