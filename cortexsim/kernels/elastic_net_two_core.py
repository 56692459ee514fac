"""The online elastic-net step of :mod:`.elastic_net` on two CPU threads.

The same step (Durbin & Willshaw 1987), one stimulus v at a time:

    p_j  = exp(-(|v - w_j|^2 - d_min) / 2K^2) / z,    z = sum_k exp(-(|v - w_k|^2 - d_min) / 2K^2)
    dw_j = alpha [ p_j (v - w_j) + beta K (laplacian w)_j ]

with the sheet's rows split in two halves (:mod:`.two_core`).  Each thread
computes its units' distances and their minimum, then its part of z, then the
new weights of its units from the weights before the step, and copies them
back.  Three exchanges per step: the two minima, the two partial sums, and a
barrier before the copy (a unit's Laplacian reads the other half's first or
last row).  The step costs milliseconds at 128 x 128, so the exchanges
(~0.3 us each on an idle machine) are negligible.

z = z_0 + z_1 sums in another order than the serial kernel's one running sum,
so results agree with the serial kernel to float32 rounding, not bit for bit
(tested); the two-thread and the one-thread-alone paths use the same order and
agree with each other exactly.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import taichi as ti

from .blocks import make_blocks
from .elastic_net import make_new_weight
from .two_core import (MAX_SLOW, SLOTS, SLOW_SPINS, WAIT_SPINS, claim_role, exchange_buffers, half_bounds,
                       launch_report, leave_if_asked, other_pair, publish, reset_counters)


class TwoCoreElasticNetKernel:
    """Online elastic-net steps of an H x W sheet on two threads (arguments as
    :class:`cortexsim.kernels.elastic_net.ElasticNetKernel`)."""

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...], torus: bool):
        H, W, D = height, width, dim
        N = H * W
        self.n_units, self.dim = N, D
        ops = make_blocks(periods)
        new_weight = make_new_weight(H, W, D, torus, ops)
        split = (H // 2) * W  # first unit of thread 1

        @ti.func
        def half_min(w: ti.template(), x: ti.template(), dist: ti.template(), t: ti.i32, half: ti.i32) -> ti.f32:
            lo, hi = half_bounds(split, N, half)
            v = ops.stimulus(x, t, D)
            m = ti.math.inf
            for j in range(lo, hi):
                d = ops.sq_dist(v, w, j)
                dist[j] = d
                m = ti.min(m, d)
            return m

        @ti.func
        def half_z(dist: ti.template(), half: ti.i32, d_min: ti.f32, inv: ti.f32) -> ti.f32:
            lo, hi = half_bounds(split, N, half)
            z = 0.0
            for j in range(lo, hi):
                z += ti.exp((dist[j] - d_min) * inv)
            return z

        @ti.func
        def half_step(w: ti.template(), w_new: ti.template(), dist: ti.template(), x: ti.template(),
                      t: ti.i32, half: ti.i32, d_min: ti.f32, inv: ti.f32, z: ti.f32, alpha: ti.f32,
                      beta_k: ti.f32):
            lo, hi = half_bounds(split, N, half)
            for j in range(lo, hi):
                new_weight(w, x, w_new, t, j, ti.exp((dist[j] - d_min) * inv) / z, alpha, beta_k)

        @ti.func
        def half_copy(w: ti.template(), w_new: ti.template(), half: ti.i32):
            lo, hi = half_bounds(split, N, half)
            for j in range(lo, hi):
                for k in ti.static(range(D)):
                    w[j, k] = w_new[j, k]

        @ti.kernel
        def train_two(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      w_new: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      dist: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                      k_width: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      alpha: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      sync: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      pair_min: ti.types.ndarray(dtype=ti.f32, ndim=1),
                      pair_unit: ti.types.ndarray(dtype=ti.i32, ndim=1),
                      beta: ti.f32, slots: ti.i32, wait_spins: ti.i32, slow_spins: ti.i32, max_slow: ti.i32,
                      t0: ti.i32, t1: ti.i32):
            reset_counters(sync)
            for _ in range(slots):
                role, alone = claim_role(sync, wait_spins)
                if role <= 1:
                    for t in range(t0, t1):
                        e = 3 * (t - t0)  # this step's first exchange
                        inv = -0.5 / (k_width[t] * k_width[t])
                        beta_k = beta * k_width[t]
                        d_min = 0.0
                        z = 0.0
                        if alone == 0:
                            m = half_min(w, x, dist, t, role)
                            publish(sync, pair_min, pair_unit, role, e, m, 0)
                            got, mo, _u = other_pair(sync, pair_min, pair_unit, role, e, slow_spins, max_slow)
                            if got == 0:  # the other thread has left: its units are ours from this step on
                                alone = 1
                                mo = half_min(w, x, dist, t, 1 - role)
                            d_min = ti.min(m, mo)
                        else:
                            d_min = ti.min(half_min(w, x, dist, t, 0), half_min(w, x, dist, t, 1))
                        if alone == 0:
                            zr = half_z(dist, role, d_min, inv)
                            publish(sync, pair_min, pair_unit, role, e + 1, zr, 0)
                            got2, zo, _u2 = other_pair(sync, pair_min, pair_unit, role, e + 1, slow_spins, max_slow)
                            z = zr + zo
                            if role == 1:
                                z = zo + zr  # z_0 + z_1 in both threads
                            half_step(w, w_new, dist, x, t, role, d_min, inv, z, alpha[t], beta_k)
                            publish(sync, pair_min, pair_unit, role, e + 2, 0.0, 0)
                            got3, _b, _u3 = other_pair(sync, pair_min, pair_unit, role, e + 2, slow_spins, max_slow)
                            half_copy(w, w_new, role)
                            if leave_if_asked(sync, role, e + 2) == 1:
                                break
                        else:
                            z = half_z(dist, 0, d_min, inv) + half_z(dist, 1, d_min, inv)
                            half_step(w, w_new, dist, x, t, 0, d_min, inv, z, alpha[t], beta_k)
                            half_step(w, w_new, dist, x, t, 1, d_min, inv, z, alpha[t], beta_k)
                            half_copy(w, w_new, 0)
                            half_copy(w, w_new, 1)

        self._train = train_two
        self._buffers = None
        self.wait_spins, self.slow_spins, self.max_slow = WAIT_SPINS, SLOW_SPINS, MAX_SLOW

    def train(self, w, w_new, dist, x, k_width, alpha, beta: float, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 (``w_new``, ``dist``: the serial kernel's scratch arrays)."""
        if t1 <= t0:
            return
        if self._buffers is None:
            self._buffers = exchange_buffers()
        sync, pair_min, pair_unit = self._buffers
        self._train(w, w_new, dist, x, k_width, alpha, sync, pair_min, pair_unit, float(beta), SLOTS,
                    self.wait_spins, self.slow_spins, self.max_slow, t0, t1)

    def last_launch(self) -> dict:
        """As :meth:`cortexsim.kernels.som_two_core.TwoCoreSomKernel.last_launch`
        (``published`` counts exchanges, three a step)."""
        return launch_report(self._buffers[0].to_numpy(), exchanges_per_step=3)
