"""Edge storage of the competitive Hebbian rule: a dense age matrix, or
per-unit adjacency slots with memory linear in N.

The rule (Martinetz & Schulten 1994; Schulten & Zeller's topology
representing network), for the nearest unit i0 and second nearest i1 of
stimulus t: connect i0-i1 with age 0, age every edge of i0 by one, remove the
edges of i0 older than T(t).  Both storages give the same edges and ages.

Dense: ``age`` (N, N) int32, age + 1 for an edge and 0 for none; 4 N^2 bytes
(40 GB at N = 10^5), O(N) per step to age the winner's row.

Adjacency slots (:class:`AdjacencySlots`): unit i keeps ``deg[i]`` neighbours
in ``nbr[i, :deg[i]]`` and their ages in ``age[i, :deg[i]]``; every edge is
stored at both endpoints with the same age (symmetric).  N (8 S + 4) bytes
for S slots per unit, O(deg^2) per step.  An edge i0-i1 that is new while i0
or i1 already holds S neighbours is never dropped: the kernel records the
step and stops (later steps of the call are skipped), and the host doubles S,
adds that edge and runs the remaining steps (:meth:`AdjacencySlots.resolve_overflow`).
The step order of the slots version, equal to the rule's: age i0's edges
other than i0-i1 (removing the old), then i0-i1 gets age 1 (0, aged once)
unless 1 > T(t); so i0's removals free slots before the new edge needs one.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import numpy as np
import taichi as ti

from ..memory import GRAPH_SLOTS

#: Slots per unit at allocation (the memory estimate's); doubled when a unit's degree would exceed it.
INITIAL_SLOTS = GRAPH_SLOTS
#: ``status[0]`` while no step overflowed.
NO_OVERFLOW = -1


@ti.func
def dense_connect(age: ti.template(), i0: ti.i32, i1: ti.i32):
    """The edge (i0, i1) with age 0 (stored as 1)."""
    if i0 != i1:
        age[i0, i1] = 1
        age[i1, i0] = 1


@ti.func
def dense_age_edge(age: ti.template(), i0: ti.i32, j: ti.i32, life: ti.f32):
    """Age the edge (i0, j), if any, by one; remove it once older than ``life``."""
    a = age[i0, j]
    if a > 0:
        a += 1
        if ti.cast(a - 1, ti.f32) > life:
            a = 0
        age[i0, j] = a
        age[j, i0] = a


@ti.func
def find_slot(nbr: ti.template(), deg: ti.template(), i: ti.i32, j: ti.i32) -> ti.i32:
    """The slot of neighbour j in unit i's list, or -1."""
    k = -1
    for s in range(deg[i]):
        if nbr[i, s] == j:
            k = s
    return k


@ti.func
def drop_slot(nbr: ti.template(), age: ti.template(), deg: ti.template(), i: ti.i32, s: ti.i32):
    """Remove slot s of unit i (the last slot moves into it)."""
    last = deg[i] - 1
    nbr[i, s] = nbr[i, last]
    age[i, s] = age[i, last]
    deg[i] = last


@ti.func
def slots_step(nbr: ti.template(), age: ti.template(), deg: ti.template(), status: ti.template(),
               t: ti.i32, i0: ti.i32, i1: ti.i32, life: ti.f32):
    """One step of the rule on the slots (one thread); an overflow sets status = (t, i0, i1)."""
    s = 0
    while s < deg[i0]:
        j = nbr[i0, s]
        if j == i1 and i0 != i1:
            s += 1  # the edge to i1 is reset below, not aged
        else:
            a = age[i0, s] + 1
            r = find_slot(nbr, deg, j, i0)
            if ti.cast(a, ti.f32) > life:
                drop_slot(nbr, age, deg, i0, s)  # slot s now holds the former last: not advanced
                drop_slot(nbr, age, deg, j, r)
            else:
                age[i0, s] = a
                age[j, r] = a
                s += 1
    if i0 != i1:
        s0 = find_slot(nbr, deg, i0, i1)
        r1 = find_slot(nbr, deg, i1, i0)
        if 1.0 > life:  # the new edge is already too old
            if s0 >= 0:
                drop_slot(nbr, age, deg, i0, s0)
                drop_slot(nbr, age, deg, i1, r1)
        elif s0 >= 0:
            age[i0, s0] = 1
            age[i1, r1] = 1
        elif deg[i0] < nbr.shape[1] and deg[i1] < nbr.shape[1]:
            nbr[i0, deg[i0]] = i1
            age[i0, deg[i0]] = 1
            deg[i0] += 1
            nbr[i1, deg[i1]] = i0
            age[i1, deg[i1]] = 1
            deg[i1] += 1
        else:
            status[0] = t
            status[1] = i0
            status[2] = i1


def edge_list_from_dense(stored: np.ndarray) -> np.ndarray:
    """(E, 3) int64 rows (i, j, age), i < j, sorted, of a dense matrix holding age + 1."""
    i, j = np.nonzero(np.triu(stored > 0, 1))
    return np.stack([i, j, stored[i, j] - 1], axis=1).astype(np.int64).reshape(-1, 3)


def dense_from_edge_list(edges: np.ndarray, n_units: int) -> np.ndarray:
    """The dense (N, N) int32 matrix (age + 1, 0 for none) of an (E, 3) edge list."""
    m = np.zeros((n_units, n_units), np.int32)
    m[edges[:, 0], edges[:, 1]] = edges[:, 2] + 1
    m[edges[:, 1], edges[:, 0]] = edges[:, 2] + 1
    return m


def check_edge_list(edges, n_units: int) -> np.ndarray:
    """``edges`` as (E, 3) int64 (i, j, age) with 0 <= i < j < N, age >= 0, no duplicates; ValueError if not."""
    e = np.asarray(edges, np.int64).reshape(-1, 3)
    if e.size and (e[:, 0].min() < 0 or e[:, 1].max() >= n_units or np.any(e[:, 0] >= e[:, 1])
                   or e[:, 2].min() < 0):
        raise ValueError(f"edge rows must be (i, j, age) with 0 <= i < j < {n_units} and age >= 0")
    if len(np.unique(e[:, :2], axis=0)) != len(e):
        raise ValueError("duplicate edges")
    return e


class DenseEdges:
    """The dense storage: the (N, N) int32 matrix as a Taichi ndarray."""

    kind = "dense"

    def __init__(self, n_units: int):
        self.n_units = n_units
        self.age = ti.ndarray(ti.i32, shape=(n_units, n_units))
        self.age.from_numpy(np.zeros((n_units, n_units), np.int32))

    def to_numpy(self) -> np.ndarray:
        """The edge list (E, 3): (i, j, age), i < j, sorted."""
        return edge_list_from_dense(self.age.to_numpy())

    def from_numpy(self, edges: np.ndarray) -> None:
        self.age.from_numpy(dense_from_edge_list(check_edge_list(edges, self.n_units), self.n_units))

    @property
    def nbytes(self) -> int:
        return 4 * self.n_units * self.n_units


class AdjacencySlots:
    """Per-unit adjacency slots (neighbour index + age), ``slots`` per unit, grown on overflow."""

    kind = "adjacency"

    def __init__(self, n_units: int, slots: int = INITIAL_SLOTS):
        self.n_units = n_units
        self._allocate(np.zeros((n_units, slots), np.int32), np.zeros((n_units, slots), np.int32),
                       np.zeros(n_units, np.int32))

    def _allocate(self, nbr: np.ndarray, age: np.ndarray, deg: np.ndarray) -> None:
        self.slots = nbr.shape[1]
        self.nbr = ti.ndarray(ti.i32, shape=nbr.shape)
        self.nbr.from_numpy(nbr)
        self.age = ti.ndarray(ti.i32, shape=age.shape)
        self.age.from_numpy(age)
        self.deg = ti.ndarray(ti.i32, shape=(self.n_units,))
        self.deg.from_numpy(deg)
        self.status = ti.ndarray(ti.i32, shape=(3,))
        self.status.from_numpy(np.array([NO_OVERFLOW, 0, 0], np.int32))

    def overflow_step(self) -> int:
        """The step whose new edge found no slot, or NO_OVERFLOW."""
        return int(self.status.to_numpy()[0])

    def resolve_overflow(self) -> int:
        """Double the slots, add the pending edge (age 1, as the kernel would), clear the flag.

        Returns the overflowing step, whose other work the kernel already did."""
        t, i0, i1 = (int(v) for v in self.status.to_numpy())
        nbr, age, deg = self.nbr.to_numpy(), self.age.to_numpy(), self.deg.to_numpy()
        grow = max(self.slots, 1)
        nbr = np.concatenate([nbr, np.zeros((self.n_units, grow), np.int32)], axis=1)
        age = np.concatenate([age, np.zeros((self.n_units, grow), np.int32)], axis=1)
        for a, b in ((i0, i1), (i1, i0)):
            nbr[a, deg[a]] = b
            age[a, deg[a]] = 1
            deg[a] += 1
        self._allocate(nbr, age, deg)
        return t

    def to_numpy(self) -> np.ndarray:
        """The edge list (E, 3): (i, j, age), i < j, sorted."""
        nbr, age, deg = self.nbr.to_numpy(), self.age.to_numpy(), self.deg.to_numpy()
        used = np.arange(self.slots)[None, :] < deg[:, None]
        i = np.broadcast_to(np.arange(self.n_units)[:, None], used.shape)[used]
        j, a = nbr[used], age[used]
        keep = i < j
        e = np.stack([i[keep], j[keep], a[keep]], axis=1).astype(np.int64).reshape(-1, 3)
        return e[np.lexsort((e[:, 1], e[:, 0]))]

    def from_numpy(self, edges: np.ndarray) -> None:
        """Replace the graph by an (E, 3) edge list (slots sized to its largest degree)."""
        e = check_edge_list(edges, self.n_units)
        both = np.concatenate([e, e[:, [1, 0, 2]]])
        both = both[np.lexsort((both[:, 1], both[:, 0]))]
        deg = np.bincount(both[:, 0], minlength=self.n_units).astype(np.int32)
        slots = INITIAL_SLOTS
        while slots < deg.max(initial=0):
            slots *= 2
        start = np.concatenate([[0], np.cumsum(deg)[:-1]])
        col = np.arange(len(both)) - start[both[:, 0]]
        nbr = np.zeros((self.n_units, slots), np.int32)
        age = np.zeros((self.n_units, slots), np.int32)
        nbr[both[:, 0], col] = both[:, 1]
        age[both[:, 0], col] = both[:, 2]
        self._allocate(nbr, age, deg)

    @property
    def nbytes(self) -> int:
        return self.n_units * (8 * self.slots + 4) + 12
