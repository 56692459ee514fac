"""Two CPU threads on one online step: each owns half of the units.

An online step of Schulten & Zeller (eq. [1] winner search, then the update
of the winner's neighbourhood) is a strict sequence: stimulus t+1 must see the
weights after stimulus t.  Splitting the *units* keeps that order exactly:

* thread r owns the units [lo_r, hi_r) (whole sheet rows for a map);
* step t: it scans its own units for the nearest to v(t), publishes
  (min, unit), waits for the other thread's pair of the same step, takes the
  lower (ties: the lower unit index, as numpy.argmin), and updates its own
  units in the winner's neighbourhood;
* the other thread never reads or writes these units, so the only exchange per
  step is one (min, unit) pair each way.

The winner is the one serial search gives (the same distances, the same tie
rule) and every unit receives the same update, so the result is bit for bit
the serial kernel's (tested).

Taichi parallelises a kernel's outermost loop over its thread pool, but gives
no thread ids and no guarantee that two iterations run at the same time.  So
the kernel loops over many iterations; the first two to run take roles 0 and 1
(an atomic counter), the rest return.  Role 0 waits a bounded time for role 1
to appear and otherwise claims it too and runs both halves alone (the same
arithmetic), so a busy or one-thread pool can never deadlock it.

A thread that waits long for the other's pair (the other was descheduled:
a loaded machine) counts it; after MAX_SLOW such waits in a launch it asks
the other to leave at the end of its step and takes over its units, so a
busy machine costs a few milliseconds per launch, not a stall per step.

This module holds the pieces every two-thread kernel uses (the claim, the
exchange, the hand-over, the launch report; the ranged 8-lane arg-min is
:func:`cortexsim.kernels.blocks.make_nearest_in_range`); the kernels are
:mod:`.som_two_core`, :mod:`.elastic_net_two_core`, :mod:`.neural_gas_two_core`
and :mod:`.gcal_two_core`.  Measurements:
docs/architecture.md, "Two cores on one map".
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import numpy as np
import taichi as ti

CLAIM = 0         # sync[CLAIM]: roles taken so far
DONE = 16         # sync[DONE * (1 + r)]: steps of this launch thread r has published (own cache line)
STOP = 48         # sync[STOP]: > 0 once a thread asked the other to leave; sync[STOP + 1]: that thread's role + 1
LEFT = 64         # sync[LEFT]: 1 + the first step of this launch the thread that left did not do
SLOW = 80         # sync[SLOW]: waits of this launch longer than slow_spins
SYNC_SIZE = 96
SLOTS = 4096      # loop iterations the kernels launch; the pool hands them out in blocks
# The kernels take these as arguments (the tests force the alone and the hand-over paths with them):
WAIT_SPINS = 400_000    # role 0's wait for a partner to appear (~10 ms) before running alone
SLOW_SPINS = 20_000     # a wait for the other's pair this long (~0.5 ms): the other was descheduled
MAX_SLOW = 4            # after this many slow waits in a launch one thread asks the other to leave


def exchange_buffers() -> tuple:
    """New (sync, pair_min, pair_unit) ndarrays for a two-thread kernel's launches: the counters
    and the two slots per thread of :func:`publish`."""
    return (ti.ndarray(ti.i32, shape=(SYNC_SIZE,)), ti.ndarray(ti.f32, shape=(4,)),
            ti.ndarray(ti.i32, shape=(4,)))


@ti.func
def reset_counters(sync: ti.template()):
    """A kernel's first task, on one thread: zero the counters of this launch (called at the
    kernel's top level, before the loop whose iterations claim the roles)."""
    ti.loop_config(serialize=True)
    for k in range(SYNC_SIZE):
        sync[k] = 0


@ti.func
def claim_role(sync: ti.template(), wait_spins: ti.i32):
    """(role, alone) for this loop iteration: role 0 or 1 works, >= 2 returns.

    ``alone`` = 1 when role 0 found no partner within wait_spins and took
    role 1 as well (the counter then reads >= 2, so a late iteration gets a
    role >= 2 and returns).
    """
    role = ti.atomic_add(sync[CLAIM], 1)
    alone = 0
    if role == 0:
        spins = 0
        while ti.atomic_add(sync[CLAIM], 0) < 2 and spins < wait_spins:
            spins += 1
        if spins >= wait_spins:
            if ti.atomic_add(sync[CLAIM], 1) == 1:
                alone = 1
    return role, alone


@ti.func
def publish(sync: ti.template(), pair_min: ti.template(), pair_unit: ti.template(), role: ti.i32,
            k: ti.i32, best: ti.f32, unit: ti.i32):
    """Thread ``role``'s (min, unit) of its k-th step of this launch, then the count.

    Two slots per thread (k % 2) suffice: a thread writes step k + 2's pair
    only after it has read the other's step k + 1 pair, which the other
    publishes only after it has read step k.  The stores precede the atomic
    (sequentially consistent) increment, so the reader that sees the count
    sees the pair.
    """
    pair_min[role * 2 + k % 2] = best
    pair_unit[role * 2 + k % 2] = unit
    ti.atomic_add(sync[DONE + DONE * role], 1)


@ti.func
def other_pair(sync: ti.template(), pair_min: ti.template(), pair_unit: ti.template(), role: ti.i32,
               k: ti.i32, slow_spins: ti.i32, max_slow: ti.i32):
    """(got, min, unit): the other thread's k-th pair of this launch, waiting for it.

    got = 0: the other thread has left before step k (its units are this
    thread's from now on).  On a loaded machine one thread is often
    descheduled while the other spins (and on Linux both share their
    group's CPU time, so the spinning starves the other): after max_slow
    waits longer than slow_spins, this thread asks the other to leave after
    its current step and carries on alone, at the serial kernel's speed.
    """
    o = 1 - role
    got = 0
    best = ti.math.inf
    unit = 0
    spins = 0
    while True:
        if ti.atomic_add(sync[DONE + DONE * o], 0) > k:
            got = 1
            break
        left = ti.atomic_add(sync[LEFT], 0)
        if left > 0 and left - 1 <= k:
            break
        spins += 1
        if spins == slow_spins:
            if ti.atomic_add(sync[SLOW], 1) == max_slow - 1:
                if ti.atomic_add(sync[STOP], 1) == 0:
                    ti.atomic_add(sync[STOP + 1], role + 1)
    if got == 1:
        best = pair_min[o * 2 + k % 2]
        unit = pair_unit[o * 2 + k % 2]
    return got, best, unit


@ti.func
def leave_if_asked(sync: ti.template(), role: ti.i32, k: ti.i32) -> ti.i32:
    """After this thread's step k: 1 (and recorded) if the other thread asked it to leave."""
    leave = 0
    if ti.atomic_add(sync[STOP], 0) > 0:
        if ti.atomic_add(sync[STOP + 1], 0) == 2 - role:  # the other's role + 1
            ti.atomic_add(sync[LEFT], k + 2)
            leave = 1
    return leave


@ti.func
def half_bounds(split: ti.template(), n: ti.template(), half: ti.i32):
    """(lo, hi) of the units [0, split) of half 0 or [split, n) of half 1."""
    lo = 0
    hi = split
    if half == 1:
        lo = split
        hi = n
    return lo, hi


@ti.func
def lower_pair(b0: ti.f32, u0: ti.i32, b1: ti.f32, u1: ti.i32):
    """The pair with the lower distance; equal ones: the lower unit (numpy.argmin's tie rule)."""
    b = b0
    u = u0
    if b1 < b0 or (b1 == b0 and u1 < u0):
        b = b1
        u = u1
    return b, u


def launch_report(sync: np.ndarray, exchanges_per_step: int = 1) -> dict:
    """How a launch ran, from its ``sync`` counters (a numpy copy): the exchanges each thread
    published, the waits longer than slow_spins, and the step from which one thread ran
    alone (None: never; 0: no partner from the start).  A kernel that exchanges k pairs a
    step passes exchanges_per_step = k."""
    if sync[LEFT] > 0:
        alone_from = (int(sync[LEFT]) - 1) // exchanges_per_step
    else:
        alone_from = 0 if sync[CLAIM] > SLOTS else None
    return {"published": (int(sync[DONE]), int(sync[2 * DONE])), "slow_waits": int(sync[SLOW]),
            "alone_from": alone_from}
