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
from .sheet_lattice import disc_half_width, make_truncated_window
from .two_core import (MAX_SLOW, SLOTS, SLOW_SPINS, WAIT_SPINS, claim_role, exchange_buffers, launch_report,
                       leave_if_asked, lower_pair, other_pair, publish, reset_counters)


class TwoCoreSomKernel:
    """Online steps of an H x W sheet (rectangular, Gaussian, Euclidean) on two threads.

    Arguments as :class:`cortexsim.kernels.som.SomKernel`.  Rows [0, H // 2)
    belong to thread 0, the others to thread 1.
    """

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool,
                 truncate: float, n_match: int | None = None):
        H, W, D = height, width, dim
        M = dim if n_match is None else n_match
        self.height, self.width = H, W
        trunc = float(truncate)
        ops = make_blocks(periods)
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

        @ti.func
        def update_rows(w: ti.template(), x: ti.template(), sigma: ti.template(), eps: ti.template(),
                        h_col: ti.template(), col_index: ti.template(),
                        t: ti.i32, s: ti.i32, role: ti.i32):
            """Eq. [7] on this thread's rows: the serial kernel's loop, other rows skipped."""
            lo, hi = rows_of(role)
            v = ops.stimulus(x, t, D)
            cut2, inv, sy, sx, ylo, yhi, xlo, xhi = step_window(sigma[t], s)
            for dx in range(xlo, xhi):
                xx = sx + dx
                if ti.static(torus):
                    xx = (xx + W) % W
                col_index[role, dx - xlo] = xx
                h_col[role, dx - xlo] = eps[t] * ti.exp(ti.cast(dx * dx, ti.f32) * inv)
            for dy in range(ylo, yhi):
                yy = sy + dy
                if ti.static(torus):
                    yy = (yy + H) % H
                rem = cut2 - ti.cast(dy * dy, ti.f32)
                if yy >= lo and yy < hi and rem >= 0.0:
                    hy = ti.exp(ti.cast(dy * dy, ti.f32) * inv)
                    m = disc_half_width(rem)
                    base = yy * W
                    for dx in range(ti.max(xlo, -m), ti.min(xhi, m + 1)):
                        c = dx - xlo
                        ops.move_toward(w, base + col_index[role, c], v, hy * h_col[role, c])

        @ti.kernel
        def train_two(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      h_col: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      col_index: ti.types.ndarray(dtype=ti.i32, ndim=2),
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
                        k = t - t0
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
                            update_rows(w, x, sigma, eps, h_col, col_index, t, s, 0)
                            update_rows(w, x, sigma, eps, h_col, col_index, t, s, 1)
                        else:
                            update_rows(w, x, sigma, eps, h_col, col_index, t, s, role)
                            if leave_if_asked(sync, role, k) == 1:
                                break

        self._train = train_two
        self._buffers = None
        # how long to wait for a partner thread, and for its pair (:mod:`.two_core`)
        self.wait_spins, self.slow_spins, self.max_slow = WAIT_SPINS, SLOW_SPINS, MAX_SLOW

    def train(self, w, x, sigma, eps, winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 (arguments as :meth:`cortexsim.kernels.som.SomKernel.train`)."""
        if t1 <= t0:
            return
        if self._buffers is None:
            self._buffers = (ti.ndarray(ti.f32, shape=(2, self.width + 1)),
                             ti.ndarray(ti.i32, shape=(2, self.width + 1)), *exchange_buffers())
        h_col, col_index, sync, pair_min, pair_unit = self._buffers
        self._train(w, x, sigma, eps, winners, h_col, col_index, sync, pair_min, pair_unit, SLOTS,
                    self.wait_spins, self.slow_spins, self.max_slow, t0, t1)

    def last_launch(self) -> dict:
        """How the last launch ran: steps each thread published, the step from which one
        thread ran alone (None: never), and the slow waits (for tests and benchmarks)."""
        return launch_report(self._buffers[2].to_numpy())
