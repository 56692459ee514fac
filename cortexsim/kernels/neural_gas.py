"""Online neural gas, optionally with the competitive Hebbian rule.

Neural gas (Martinetz, Berkovich & Schulten 1993).  For stimulus v(t) rank
the units by distance, k_i = #{j : ||v - w_j|| < ||v - w_i||} (the nearest
has k = 0), and move every unit

    w_i <- w_i + eps(t) * exp(-k_i / lambda(t)) * (v - w_i).

Ranking instead of a lattice neighbourhood gives a vector quantiser with no
fixed topology, whose distortion follows a gradient descent of an energy
(unlike the plain SOM rule).  Only the K(t) nearest units are ranked and moved
(the rest would move by less than ``tol`` of the winner's step):
:mod:`.select` finds them and bounds what is neglected.

Competitive Hebbian learning (Martinetz & Schulten 1994), the topology
representing network: connect the nearest unit i0 and the second nearest i1
(age t_i0i1 = 0), then age every edge of i0 by one and remove those of i0
older than T(t).  An edge therefore ages only when one of its endpoints wins.
The graph converges to the induced ("masked") Delaunay triangulation of the
data manifold.

Edge state (:mod:`.chl_graph`): per-unit adjacency slots, memory linear in N
and O(deg^2) per step, or the dense symmetric (N, N) int32 matrix (age + 1,
0 for none), O(N) per step; both give the same edges and ages.

Per-step arrays (computed by the models from the schedules):
``schedule`` (T, 3) float32: 1/lambda, eps, T (edge lifetime);
``k_and_winners`` (T, 3) int32: K on input; nearest and second nearest unit
on output.

Batch neural gas is in :mod:`.batch_neural_gas`; :func:`ranks_needed`,
:func:`max_ranks` and :func:`batch_neural_gas_epoch` are re-exported here.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import taichi as ti

from .batch_neural_gas import batch_neural_gas_epoch
from .blocks import make_blocks
from .chl_graph import NO_OVERFLOW, dense_age_edge, dense_connect, slots_step
from .neural_gas_two_core import TwoCoreNeuralGasKernel, runs_of
from .select import METHODS, make_block_selection, make_k_nearest, max_ranks, ranks_needed

__all__ = ["NeuralGasKernel", "make_neural_gas_kernel", "ranks_needed", "max_ranks",
           "batch_neural_gas_epoch"]


class NeuralGasKernel:
    """Compiled neural-gas (+ optional CHL) kernels for N units in D dimensions.

    Use :func:`make_neural_gas_kernel`, which caches instances.  With CHL the
    kernels for each edge storage (:mod:`.chl_graph`) are built on first use.
    """

    def __init__(self, n_units: int, dim: int, periods: tuple, mode: str, k_max: int,
                 chl: bool, block_size: int, unroll: int = 8, select: str = "auto"):
        N, D = n_units, dim
        self.n_units, self.dim, self.periods, self.mode = N, D, periods, mode
        self.k_max, self.chl, self.unroll = k_max, chl, unroll
        if select not in METHODS:
            raise ValueError(f"select must be auto, insert or quick, got {select!r}")
        self.select = select
        # parallel mode: blocks of block_size units each select their own K nearest
        self.n_blocks = (N + block_size - 1) // block_size
        self._block_size = block_size
        self._kernels = {}
        self._two_core = None
        if mode == "dual":  # two threads where they rank by insertion, the serial kernel elsewhere
            self._two_core = TwoCoreNeuralGasKernel(N, D, periods, k_max)

    def _build(self, storage: str):
        """(serial, parallel) kernels; ``storage``: "none", "dense" or "adjacency"."""
        N, D, U, k_max, n_blocks = self.n_units, self.dim, self.unroll, self.k_max, self.n_blocks
        chl, dense, slots = storage != "none", storage == "dense", storage == "adjacency"
        ops = make_blocks(self.periods)
        k_nearest = make_k_nearest(N, ops, self.select)
        select_block, merge_blocks = make_block_selection(N, self._block_size, k_max, ops)

        @ti.func
        def running(status: ti.template(), t: ti.i32) -> ti.i32:
            # step t runs unless an earlier step of this call overflowed the slots
            go = 1
            if ti.static(slots):
                if status[0] != NO_OVERFLOW and status[0] < t:
                    go = 0
            return go

        @ti.kernel
        def train_serial(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         schedule: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         k_and_winners: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         nbr: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         age: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         deg: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         status: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         cand_dist: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         cand_unit: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         t0: ti.i32, t1: ti.i32):
            ti.loop_config(serialize=True)
            for t in range(t0, t1):
                if running(status, t):
                    # the stimulus in registers: the buffer writes of the selection would
                    # otherwise make the compiler reload x[t, :] for every unit
                    v = ops.stimulus(x, t, D)
                    n = k_nearest(w, v, cand_dist, cand_unit, k_and_winners[t, 0])
                    inv_lam = schedule[t, 0]
                    eps = schedule[t, 1]
                    for r in range(n):
                        ops.move_toward(w, cand_unit[0, r], v, eps * ti.exp(-ti.cast(r, ti.f32) * inv_lam))
                    i0 = cand_unit[0, 0]
                    i1 = i0
                    if n > 1:
                        i1 = cand_unit[0, 1]
                    k_and_winners[t, 1] = i0
                    k_and_winners[t, 2] = i1
                    if ti.static(dense):
                        dense_connect(age, i0, i1)
                        for j in range(N):
                            dense_age_edge(age, i0, j, schedule[t, 2])
                    if ti.static(slots):
                        slots_step(nbr, age, deg, status, t, i0, i1, schedule[t, 2])

        @ti.kernel
        def train_parallel(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           schedule: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           k_and_winners: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           nbr: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           age: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           deg: ti.types.ndarray(dtype=ti.i32, ndim=1),
                           status: ti.types.ndarray(dtype=ti.i32, ndim=1),
                           cand_dist: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           cand_unit: ti.types.ndarray(dtype=ti.i32, ndim=2),
                           t0: ti.i32, count: ti.i32):
            # Each step: per-block selections (parallel), their merge and the new
            # edge (one thread; with slots also the ageing, O(deg^2)), the moves of
            # the K nearest and, dense, the ageing of the winner's row (parallel).
            # Steps unrolled; step u runs if u < count (and no earlier overflow).
            for u in ti.static(range(U)):
                for b in range(n_blocks):
                    if u < count:
                        t = t0 + u
                        if running(status, t):
                            select_block(w, ops.stimulus(x, t, D), cand_dist, cand_unit, b,
                                         k_and_winners[t, 0])
                ti.loop_config(serialize=True)
                for _ in range(1):
                    if u < count:
                        t = t0 + u
                        if running(status, t):
                            n = merge_blocks(cand_dist, cand_unit, k_and_winners[t, 0])
                            i0 = cand_unit[n_blocks, 0]
                            i1 = i0
                            if n > 1:
                                i1 = cand_unit[n_blocks, 1]
                            k_and_winners[t, 1] = i0
                            k_and_winners[t, 2] = i1
                            if ti.static(dense):
                                dense_connect(age, i0, i1)
                            if ti.static(slots):
                                slots_step(nbr, age, deg, status, t, i0, i1, schedule[t, 2])
                for r in range(k_max):
                    if u < count:
                        t = t0 + u
                        if running(status, t):
                            if r < cand_unit[n_blocks, k_max]:
                                ops.move_toward(w, cand_unit[n_blocks, r], ops.stimulus(x, t, D),
                                                schedule[t, 1] * ti.exp(-ti.cast(r, ti.f32) * schedule[t, 0]))
                if ti.static(dense):
                    for j in range(N):
                        if u < count:
                            t = t0 + u
                            dense_age_edge(age, k_and_winners[t, 1], j, schedule[t, 2])

        return train_serial, train_parallel

    def _scratch(self):
        # Allocated per call, never cached: a re-initialised Taichi (another arch)
        # invalidates ndarrays, while this cached object outlives it.
        if self.mode in ("serial", "dual"):  # the rows of select.make_k_nearest
            return (ti.ndarray(ti.f32, shape=(2, self.n_units)),
                    ti.ndarray(ti.i32, shape=(3, self.n_units + 1)))
        rows = self.n_blocks + 1  # the rows of select.make_block_selection
        return (ti.ndarray(ti.f32, shape=(rows, self.k_max)),
                ti.ndarray(ti.i32, shape=(rows, self.k_max + 1)))

    def train(self, w, x, schedule, k_and_winners, graph, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 on ``w`` (Taichi ndarray (N, D)).

        ``x`` (T, D) stimuli, ``schedule`` and ``k_and_winners`` the per-step
        arrays of the module docstring (K = ``k_and_winners[:, 0]`` must not
        exceed ``k_max``).  ``graph`` (ignored, may be None, without CHL): a
        :class:`~.chl_graph.AdjacencySlots` or :class:`~.chl_graph.DenseEdges`,
        or the dense (N, N) int32 ndarray itself.  Slots that overflow are
        doubled and the remaining steps run again, so no edge is ever dropped.
        """
        if t1 <= t0:
            return
        storage = "none"
        one = ti.ndarray(ti.i32, shape=(1, 1))
        nbr, age, deg, status = one, one, ti.ndarray(ti.i32, shape=(1,)), ti.ndarray(ti.i32, shape=(3,))
        if self.chl and graph is not None:
            storage = getattr(graph, "kind", "dense")
            if storage == "dense":
                age = getattr(graph, "age", graph)
        if storage not in self._kernels:
            self._kernels[storage] = self._build(storage)
        serial, parallel = self._kernels[storage]
        cand_dist, cand_unit = self._scratch()
        if self.mode == "dual":
            runs = runs_of(self._two_core.dual_steps(k_and_winners.to_numpy()[t0:t1, 0]))
            for a, b, two in runs:
                if two:
                    self._two_core.train(w, x, schedule, k_and_winners, t0 + a, t0 + b)
                else:
                    serial(w, x, schedule, k_and_winners, nbr, age, deg, status, cand_dist, cand_unit,
                           t0 + a, t0 + b)
            return
        while t0 < t1:
            if storage == "adjacency":
                nbr, age, deg, status = graph.nbr, graph.age, graph.deg, graph.status
            if self.mode == "serial":
                serial(w, x, schedule, k_and_winners, nbr, age, deg, status, cand_dist, cand_unit, t0, t1)
            else:
                for t in range(t0, t1, self.unroll):
                    parallel(w, x, schedule, k_and_winners, nbr, age, deg, status, cand_dist, cand_unit,
                             t, min(self.unroll, t1 - t))
            if storage != "adjacency" or graph.overflow_step() == NO_OVERFLOW:
                return
            t0 = graph.resolve_overflow() + 1


@lru_cache(maxsize=64)
def make_neural_gas_kernel(n_units: int, dim: int, periods: tuple, mode: str, k_max: int,
                           chl: bool = False, select: str = "auto") -> NeuralGasKernel:
    """A cached :class:`NeuralGasKernel` for this structure (compiled on first use).

    ``k_max`` bounds K(t) (see :func:`max_ranks`); ``chl`` adds the competitive
    Hebbian rule.  In parallel mode each block holds at least 4 K_max units, so
    the serial merge sees few candidates per block.  ``select`` (serial mode):
    ``"auto"`` the cheaper selection per step, ``"insert"`` or ``"quick"`` one
    of its two paths for every K (for tests and timings; :mod:`.select`).
    """
    if n_units < 1 or dim < 1:
        raise ValueError("n_units and dim must be >= 1")
    if not 1 <= k_max <= n_units:
        raise ValueError(f"k_max must be in [1, n_units], got {k_max}")
    if mode not in ("serial", "parallel", "dual"):
        raise ValueError(f"mode must be serial, parallel or dual, got {mode!r}")
    if mode == "dual" and chl:
        raise ValueError("the dual (two-thread) neural gas has no competitive Hebbian rule; run a TRN serial")
    block_size = max(64, 4 * k_max)
    return NeuralGasKernel(n_units, dim, tuple(periods), mode, k_max, chl, block_size,
                           select=select)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_neural_gas_kernel.cache_clear)
