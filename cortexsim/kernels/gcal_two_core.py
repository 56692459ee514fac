"""A block of GCAL's V1 iterations in one launch, on two CPU threads.

Each iteration (Stevens et al. 2013; :mod:`.gcal`) is a sequence of phases
over V1's units: the afferent input and first state, the settling steps
(eq. 3), and learning with the homeostatic threshold (eqs. 4-5).  Within a
phase every unit depends only on the previous phase's arrays, so the sheet's
rows are split between two threads (thread r: rows r, r + 2, ..., which
shares the stimulus-driven activity out evenly) and the threads meet once
per phase.  The parallel loops of the graph path cost a thread-pool round
trip each; a phase is a fraction of a millisecond of work on the CPU preset,
and a pool whose worker must first wake (seen here: idle virtual CPUs) runs
most of such short loops on one thread.  Here the two threads wait on each other
spinning, the way :mod:`.two_core` meets for the online SOM, and a block of
iterations (its LGN activity precomputed by ``lgn_block``) is one launch.

Every unit runs the same functions as the graph path (``GCALKernel.unit``)
on the same inputs, whichever thread computes it, so the result does not
depend on whether the two threads met, one ran alone from the start, or one
took over the other's rows (:mod:`.two_core`'s claim and hand-over).
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import taichi as ti

from .two_core import (MAX_SLOW, SLOTS, SLOW_SPINS, WAIT_SPINS, claim_role, exchange_buffers, launch_report,
                       leave_if_asked, other_pair, publish, reset_counters)

nd1 = ti.types.ndarray(dtype=ti.f32, ndim=1)
nd2 = ti.types.ndarray(dtype=ti.f32, ndim=2)
nd3 = ti.types.ndarray(dtype=ti.f32, ndim=3)
ni1 = ti.types.ndarray(dtype=ti.i32, ndim=1)


class TwoCoreGCAL:
    """V1 iterations t0 <= t < t1 of a :class:`cortexsim.kernels.gcal.GCALKernel`: training, or
    the settled responses with learning off."""

    def __init__(self, kernel):
        u, NV, S, sparse = kernel.unit, kernel.geom.n_v1, kernel.n_settle - 1, kernel.sparse
        T = ti.template()
        n_phases = S + 2           # afferent, S settling steps, learning
        final_is_b = S % 2 == 1    # the settled state is in act_b (kernel.final_buffer == 1)

        @ti.func
        def phase(ph, t, role, on: T, off: T, w_aff: T, w_exc: T, w_inh: T,
                  aff_in: T, act_a: T, act_b: T, theta: T, avg: T, inh_rate: T, aff_strength: ti.f32,
                  exc_strength: ti.f32, inh_strength: ti.f32, aff_rate: ti.f32, beta: ti.f32, lam: ti.f32,
                  mu: ti.f32, learn: ti.i32, out: T):
            """Phase ``ph`` of iteration t on the rows role, role + 2, ... of V1; the last phase
            learns (``learn`` = 1) or copies the settled state into out[t] (learning and the
            threshold untouched)."""
            # Each settling step reads its source's row spans (kernels.gcal.exc_reach), which the
            # phase before wrote: every thread records the spans of the rows it computed, and the
            # threads meet between phases.
            src_buf = (ph + 1) % 2  # settling step ph - 1 reads act_a (0) when ph is odd
            for i in range((NV - role + 1) // 2):
                r = role + 2 * i
                lo, hi = 0, NV - 1
                if ph >= 1 and ph <= S and ti.static(sparse):
                    lo, hi = u.exc_reach(src_buf, r)
                first, last = NV, -1
                for c in range(NV):
                    j = r * NV + c
                    v = 0.0
                    if ph == 0:
                        v = u.afferent(j, t, on, off, w_aff, aff_in, act_a, theta, aff_strength)
                    elif ph <= S:
                        if ph % 2 == 1:  # settling step ph - 1: act_a -> act_b, then back
                            v = u.settle(j, lo, hi, aff_in, w_exc, w_inh, act_a, act_b, theta, exc_strength,
                                         inh_strength)
                        else:
                            v = u.settle(j, lo, hi, aff_in, w_exc, w_inh, act_b, act_a, theta, exc_strength,
                                         inh_strength)
                    elif learn == 1:
                        if ti.static(final_is_b):
                            u.learn(j, t, on, off, act_b, w_aff, w_inh, theta, avg, inh_rate, aff_rate, beta, lam, mu)
                        else:
                            u.learn(j, t, on, off, act_a, w_aff, w_inh, theta, avg, inh_rate, aff_rate, beta, lam, mu)
                    else:
                        if ti.static(final_is_b):
                            out[t, j] = act_b[u.padded(j)]
                        else:
                            out[t, j] = act_a[u.padded(j)]
                    if v > 0.0:
                        first = ti.min(first, c)
                        last = c
                if ph <= S:  # the spans of the state just written (act_a after phase 0)
                    u.set_span(ph % 2, r, first, last)

        @ti.kernel
        def train_two(on: nd1, off: nd1, w_aff: nd1, w_exc: nd1, w_inh: nd1,
                      aff_in: nd1, act_a: nd1, act_b: nd1, theta: nd1, avg: nd1, inh_rate: nd1,
                      aff_strength: ti.f32, exc_strength: ti.f32, inh_strength: ti.f32, aff_rate: ti.f32,
                      beta: ti.f32, lam: ti.f32, mu: ti.f32, sync: ni1, pair_min: nd1, pair_unit: ni1,
                      slots: ti.i32, wait_spins: ti.i32, slow_spins: ti.i32, max_slow: ti.i32,
                      t0: ti.i32, t1: ti.i32, learn: ti.i32, out: nd2):
            reset_counters(sync)
            for _ in range(slots):
                role, alone = claim_role(sync, wait_spins)
                if role <= 1:
                    stop = 0
                    for t in range(t0, t1):
                        for ph in range(n_phases):
                            # The phase's one call site: both threads, a thread alone, and a thread
                            # taking over the other's rows run the same compiled code (two call sites
                            # with constant roles compiled to different roundings, measured).
                            first, count = role, 1
                            if alone == 1:
                                first, count = 0, 2
                            while count > 0:
                                for q in range(count):
                                    phase(ph, t, (first + q) % 2, on, off, w_aff, w_exc, w_inh,
                                          aff_in, act_a, act_b, theta, avg, inh_rate, aff_strength, exc_strength,
                                          inh_strength, aff_rate, beta, lam, mu, learn, out)
                                count = 0
                                if alone == 0:
                                    k = (t - t0) * n_phases + ph
                                    publish(sync, pair_min, pair_unit, role, k, 0.0, 0)
                                    got, _m, _u = other_pair(sync, pair_min, pair_unit, role, k, slow_spins, max_slow)
                                    if got == 0:  # the other left before this phase: its rows are ours from here
                                        alone = 1
                                        first, count = 1 - role, 1
                                    elif leave_if_asked(sync, role, k) == 1:
                                        stop = 1
                            if stop == 1:
                                break
                        if stop == 1:
                            break

        self._train = train_two
        self._buffers = None
        self._dummy = None
        # how long to wait for a partner thread, and for its phase (:mod:`.two_core`)
        self.wait_spins, self.slow_spins, self.max_slow = WAIT_SPINS, SLOW_SPINS, MAX_SLOW
        self.n_phases = n_phases

    def train(self, args: dict, t0: int, t1: int) -> None:
        """Iterations t0 <= t < t1 on ``args`` (the arrays and scalars of
        :data:`cortexsim.kernels.gcal.ARRAY_ARGS` / ``SCALAR_ARGS``), each with learning."""
        if self._dummy is None:
            self._dummy = ti.ndarray(ti.f32, shape=(1, 1))
        self._launch(args, t0, t1, 1, self._dummy)

    def respond(self, args: dict, t0: int, t1: int, out) -> None:
        """Settle iterations t0 <= t < t1 with learning and homeostasis off; out[t] (an (n, N)
        ndarray) receives iteration t's settled V1 activity (unpadded, row-major)."""
        self._launch(args, t0, t1, 0, out)

    def _launch(self, args: dict, t0: int, t1: int, learn: int, out) -> None:
        if t1 <= t0:
            return
        if self._buffers is None:
            self._buffers = exchange_buffers()
        sync, pair_min, pair_unit = self._buffers
        a = args
        self._train(a["on"], a["off"], a["w_aff"], a["w_exc"], a["w_inh"],
                    a["aff_in"], a["act_a"], a["act_b"], a["theta"], a["avg"], a["inh_rate"], a["aff_strength"],
                    a["exc_strength"], a["inh_strength"], a["aff_rate"], a["beta"], a["lam"], a["mu"],
                    sync, pair_min, pair_unit, SLOTS, self.wait_spins, self.slow_spins, self.max_slow,
                    int(t0), int(t1), int(learn), out)

    def last_launch(self) -> dict:
        """How the last launch ran (:func:`cortexsim.kernels.two_core.launch_report`; one
        exchange per phase)."""
        return launch_report(self._buffers[0].to_numpy(), self.n_phases)
