"""A kernel's working copy of a codebook, one Taichi field per dimension ("columns").

The models keep their weights as an (N, D) ndarray, unit by unit (the state
they save, pickle and hand to every kernel).  A long serial launch of the
online rule (Schulten & Zeller eq. [7]) works better on columns: the weights
of one dimension for consecutive units lie next to each other, so that a run
of units along a sheet row is moved by vector instructions, and the winner
search of eq. [1] reads each dimension as one stream.  Two things are needed
for the compiler (LLVM, through Taichi) to emit them, both measured on the
optimised IR: fields rather than ndarrays (after a store through an ndarray
Taichi reloads the array's address, which blocks vectorising the stores) and
one field per dimension (one (D, N) field left most lanes scalar).

The kernel copies the ndarray into its columns at the start of a launch and
back at the end: two passes over N x D floats per launch, which the launches
of thousands of steps that the models make do not notice.

The fields live in their own SNode tree, freed once the kernel that owns them
is gone (Taichi has a bounded number of trees, and a test run builds hundreds
of sheets); a re-initialisation of Taichi frees every tree itself.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import weakref

import taichi as ti

_pending: list = []           # trees of collected owners, destroyed at the next allocation
_live: "weakref.WeakSet[WorkingColumns]" = weakref.WeakSet()


class WorkingColumns:
    """D float32 fields of n entries each (``fields``), allocated by :meth:`allocate`.

    ``fields`` is a list that exists from construction, so Taichi functions
    can close over it before the fields are allocated (they are looked up when
    the kernel compiles, at its first launch).
    """

    def __init__(self, n: int, dim: int):
        self.n, self.dim = int(n), int(dim)
        self.fields: list = []
        self._tree = None
        _live.add(self)

    @property
    def allocated(self) -> bool:
        return self._tree is not None

    def allocate(self) -> None:
        """Allocate the fields (once; call before the first launch of a kernel that uses them)."""
        if self._tree is not None:
            return
        free_pending()
        builder = ti.FieldsBuilder()
        fields = [ti.field(ti.f32) for _ in range(self.dim)]
        for f in fields:
            builder.dense(ti.i, self.n).place(f)
        self._tree = builder.finalize()
        self.fields[:] = fields

    def __del__(self):
        # not destroyed here: a collection can run inside Taichi's own calls; and at interpreter
        # exit the module's globals may already be gone (None), with Taichi's trees
        if self._tree is not None and _pending is not None:
            _pending.append(self._tree)


def free_pending() -> None:
    """Destroy the trees of columns whose owners have been collected."""
    while _pending:
        _pending.pop().destroy()


def forget_all() -> None:
    """After a re-initialisation: Taichi has freed every tree already."""
    _pending.clear()
    for c in list(_live):
        c._tree = None
        c.fields.clear()


def make_column_copies(columns: WorkingColumns):
    """Taichi functions ``load(w)`` and ``store(w)``: the (N, D) ndarray w into the columns, and back.

    Each is a top-level loop over the units (parallel on a CPU's threads); call
    them outside a serialised loop.
    """
    cols = columns.fields
    N, D = columns.n, columns.dim

    @ti.func
    def load(w: ti.template()):
        for i in range(N):
            for k in ti.static(range(D)):
                cols[k][i] = w[i, k]

    @ti.func
    def store(w: ti.template()):
        for i in range(N):
            for k in ti.static(range(D)):
                w[i, k] = cols[k][i]

    return load, store


@ti.func
def no_copy(w: ti.template()):
    """In place of ``load`` / ``store`` for a kernel that works on the ndarray itself."""
    pass


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(forget_all)
