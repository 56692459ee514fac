"""Online Kohonen update of a 2-D sheet (Schulten & Zeller eqs. [1], [7]-[10]).

For stimulus v(t) with winner s = argmin_j ||v - w_j|| (eq. [1]), every unit
j of the H x W sheet moves

    w_j(t) = w_j(t-1) + eps(t) * h_js(t) * (v(t) - w_j(t-1))            [7]
    h_js   = exp(-||j - s||^2 / (2 sigma(t)^2))                          [9]

where ||j - s|| is the distance on the lattice: the minimum-image distance
on a torus (periodic sheet, the cortical default), the plain one on an open
plane.  Along periodic *input* dimensions (the retina's x, y on the torus)
both the winner's distance and the update direction v - w take the shortest
way round, and w is wrapped back into [0, period) (:mod:`.blocks`).

Truncation: units with ||j - s|| > truncate * sigma are left unchanged; with
the default truncate = 4 the largest neglected h is exp(-8) = 3.4e-4 of the
winner's update.

The schedules eps(t), sigma(t) (eqs. [8], [10]) are computed by the models and
passed in as per-step arrays, so a kernel never needs to know them.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

import math
from functools import lru_cache

import taichi as ti

from .blocks import make_blocks
from .columns import WorkingColumns, make_column_copies, no_copy
from .parallel_online import ParallelOnlineKernel, windowed_sheet
from .sheet_lattice import make_lattice, make_neighborhood, make_truncated_window
from .som_candidates import BLOCKS, MIN_UNITS, PARTS, make_candidate_steps, recheck_share
from .som_two_core import TwoCoreSomKernel

MAX_BLOCK = max(BLOCKS)


class SomKernel:
    """Compiled online-SOM training kernels for one sheet structure.

    Use :func:`make_som_kernel`, which caches instances.
    """

    def __init__(self, height: int, width: int, dim: int, periods: tuple[float, ...],
                 torus: bool, mode: str, truncate: float, unroll: int = 8,
                 n_match: int | None = None, search_ahead: bool | None = None,
                 columns: bool | None = None):
        self.height, self.width, self.dim = height, width, dim
        self.periods, self.torus, self.mode = periods, torus, mode
        self.truncate = float(truncate)
        self.unroll = unroll
        self.n_units = height * width
        H, W, D, N = height, width, dim, self.n_units
        M = dim if n_match is None else n_match  # leading dims that take part in the winner search
        self.n_match = M
        trunc = self.truncate
        ops = make_blocks(periods)
        # the serial kernel of a large sheet works on a copy of the weights in columns
        # (:mod:`.columns`); a small one on the weights themselves: the copy and the unrolled
        # runs add compile time that only a large sheet's steps pay back
        columns = N >= MIN_UNITS if columns is None else bool(columns)
        self.columns = columns
        self._columns = WorkingColumns(N, D) if columns else None
        work_ops = make_blocks(periods, columns=self._columns) if columns else ops
        load_columns, store_columns = (make_column_copies(self._columns) if columns
                                       else (no_copy, no_copy))

        step_window = make_truncated_window(height, width, torus, trunc)

        # small sheets compile without the blocks (they would not pay, and compiling them costs ~8 s)
        search_ahead = N >= MIN_UNITS if search_ahead is None else bool(search_ahead)
        self.search_ahead = search_ahead
        steps = make_candidate_steps(H, W, D, M, work_ops, torus, trunc, step_window, search_ahead,
                                     chunks=columns)
        # late steps in search-ahead blocks (:mod:`.som_candidates`); the tests raise it to force them
        self.recheck_share = recheck_share(N) if search_ahead else 0.0

        @ti.kernel
        def train_serial(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         sigma: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         eps: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         winners: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         h_row: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         h_col: ti.types.ndarray(dtype=ti.f32, ndim=1),
                         cd: ti.types.ndarray(dtype=ti.f32, ndim=2),
                         ci: ti.types.ndarray(dtype=ti.i32, ndim=2),
                         stamp: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         moved: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         epochs: ti.types.ndarray(dtype=ti.i32, ndim=1),
                         share: ti.f32, t0: ti.i32, t1: ti.i32):
            load_columns(w)
            ti.loop_config(serialize=True)
            for _ in range(1):
                t = t0
                epoch = epochs[0]
                b = 0  # the step's place in its block
                L = 0
                kind = -1
                n_moved = 0
                # one call site each of the search, the winner and the update (compile time)
                while t < t1:
                    if b == L:  # a new block, or an ordinary step (L = 1, kind = -1)
                        L = 1
                        kind = -1
                        if ti.static(search_ahead):
                            if share > 0.0:
                                L, kind = steps.plan(sigma, t, t1, share)
                            if kind >= 0:
                                epoch += 1
                                steps.search(w, x, cd, ci, t, kind, 0, steps.parts)
                        b = 0
                        n_moved = 0
                    # eq. [1] over the matched dimensions, the stimulus in registers
                    s = steps.winner(w, ops.stimulus(x, t, M), b, kind, cd, ci, stamp, moved, n_moved, epoch)
                    winners[t] = s
                    track = 0
                    if kind >= 0:
                        track = 1
                    n_moved = steps.update(w, x, sigma, eps, t, s, h_row, h_col, stamp, moved,
                                           n_moved, epoch, track)
                    b += 1
                    t += 1
                epochs[0] = epoch
            store_columns(w)

        @ti.func
        def lattice_d2(j: ti.i32, s: ti.i32) -> ti.f32:
            """||j - s||^2 on the sheet (minimum image on a torus)."""
            dy = ti.abs(j // W - s // W)
            dx = ti.abs(j % W - s % W)
            if ti.static(torus):
                dy = ti.min(dy, H - dy)
                dx = ti.min(dx, W - dx)
            return ti.cast(dx * dx + dy * dy, ti.f32)

        # dual mode: the same steps, each of two CPU threads on half of the rows (exact)
        self._two_core = (TwoCoreSomKernel(H, W, D, periods, torus, trunc, n_match, search_ahead, columns)
                          if mode == "dual" else None)
        # parallel mode: the blocked arg-min of eq. [1], then eq. [7] for all units
        self._parallel = ParallelOnlineKernel(N, D, M, ops, ops.scan_argmin, lattice_d2,
                                              make_neighborhood("gaussian"), trunc, unroll,
                                              sheet=windowed_sheet(N, make_lattice(H, W, torus, "rectangular")))
        self._train_serial = train_serial
        self._h_row = None

    def _allocate_serial(self) -> None:
        # the factorised Gaussian's tables of one step
        if self._columns is not None:
            self._columns.allocate()
        self._h_row = ti.ndarray(ti.f32, shape=(self.height + 1,))
        self._h_col = ti.ndarray(ti.f32, shape=(self.width + 1,))
        # the search-ahead state: part minima of a block, each unit's last block, the moved list
        n = self.n_units if self.search_ahead else 1
        stamp = ti.ndarray(ti.i32, shape=(n,))
        stamp.fill(-1)
        epochs = ti.ndarray(ti.i32, shape=(1,))
        epochs.fill(0)
        self._block_state = (ti.ndarray(ti.f32, shape=(MAX_BLOCK, PARTS)),
                             ti.ndarray(ti.i32, shape=(MAX_BLOCK, PARTS)), stamp,
                             ti.ndarray(ti.i32, shape=(n,)), epochs)

    def blocks_run(self) -> int:
        """Search-ahead blocks the serial kernel has run so far (for tests and benchmarks)."""
        return 0 if self._h_row is None else int(self._block_state[4].to_numpy()[0])

    def train(self, w, x, sigma, eps, winners, t0: int, t1: int) -> None:
        """Run online steps t0 <= t < t1 on the weights ``w`` (Taichi ndarray (N, D)).

        ``x`` (T, D), ``sigma`` (T,), ``eps`` (T,) and ``winners`` (T,) are
        Taichi ndarrays (or numpy arrays) indexed by step; the winners of the
        steps are written to ``winners``.
        """
        if t1 <= t0:
            return
        if self.mode == "serial":
            if self._h_row is None:
                self._allocate_serial()
            self._train_serial(w, x, sigma, eps, winners, self._h_row, self._h_col,
                               *self._block_state, self.recheck_share, t0, t1)
            return
        if self._two_core is not None:
            self._two_core.train(w, x, sigma, eps, winners, t0, t1)
            return
        self._parallel.train(w, x, sigma, eps, winners, t0, t1)


@lru_cache(maxsize=64)
def make_som_kernel(height: int, width: int, dim: int, periods: tuple[float, ...],
                    torus: bool, mode: str, truncate: float = 4.0,
                    n_match: int | None = None, search_ahead: bool | None = None,
                    columns: bool | None = None) -> SomKernel:
    """A cached :class:`SomKernel` for this structure (compiled on first use).

    ``n_match``: only the first n_match dimensions choose the winner; the
    others (e.g. the motor vector V_j of Schulten & Zeller eq. [6]) are output
    dimensions, learned by the same rule [7] but not matched.  None: all
    dimensions.  ``search_ahead``: compile the exact search-ahead blocks of
    :mod:`.som_candidates` (None: for sheets of at least MIN_UNITS units).
    ``columns``: work on a column copy of the weights, moved in vector
    instructions (:mod:`.columns`; None: for sheets of at least MIN_UNITS
    units).  Neither choice changes a result.
    """
    if n_match is not None and not 1 <= n_match <= dim:
        raise ValueError(f"n_match must be in 1..{dim}, got {n_match}")
    if height < 1 or width < 1:
        raise ValueError("sheet height and width must be >= 1")
    if not math.isfinite(truncate) or truncate <= 0:
        raise ValueError("truncate must be > 0")
    return SomKernel(height, width, dim, periods, torus, mode, truncate, n_match=n_match,
                     search_ahead=search_ahead, columns=columns)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_som_kernel.cache_clear)
