"""Topology representing network: neural gas + competitive Hebbian rule
(Martinetz & Schulten 1994)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError
from ..graph.delaunay import graph_topographic_error
from ..graph.edges import to_networkx, to_sparse
from ..kernels.chl_graph import AdjacencySlots, DenseEdges, check_edge_list, edge_list_from_dense
from ..validation import check_choice, check_schedule
from .compat import renamed
from .neural_gas import NeuralGas

#: The dense storage's (N, N) int32 matrix is 256 MiB at this size; the adjacency slots have no such bound.
MAX_DENSE_UNITS = 8192
EDGE_STORAGES = ("adjacency", "dense")


class TopologyRepresentingNetwork(NeuralGas):
    """Neural gas whose units are connected by the competitive Hebbian rule.

    Each step, after ranking the units for stimulus v, the nearest unit i0
    and the second nearest i1 are joined (their edge's age reset to 0), every
    edge of i0 ages by one, and edges of i0 older than the lifetime T(t) are
    removed.  For units dense on the data manifold M the graph becomes the
    induced Delaunay triangulation of M (Schulten & Zeller, Figs. 2 and 3).

    Parameters
    ----------
    lifetime : edge lifetime T, a number or (T_i, T_f), annealed exponentially
        like lambda and eps; default 20 -> 200.
    edge_storage : ``"adjacency"`` (per-unit neighbour slots, memory linear in N:
        ~132 bytes per unit at 16 slots, doubled only where a degree needs it) or
        ``"dense"`` (the (N, N) int32 age matrix, N <= 8192); the same edges and ages.
    Other parameters as :class:`NeuralGas` (always the online algorithm).

    Attributes
    ----------
    cluster_centers_, labels_, t_, seed_, n_features_in_ : as :class:`NeuralGas`.
    lifetime_schedule_ : T(t).
    edges_ : (E, 2) int64 array of the edges, i < j, sorted.
    edge_ages_ : (E,) int array of their ages (steps won by an endpoint since last refreshed).
    """

    _kind = "trn"
    _chl = True
    _device_attrs = ("_w", "_graph")
    algorithm = "online"  # not parameters: the competitive Hebbian rule needs the online steps
    n_epochs = 1

    def __init__(self, n_units: int = 200, dim: int | None = None,
                 periods: Sequence[float | None] | None = None,
                 lam: float | Sequence[float] = (10.0, 0.01),
                 epsilon: float | Sequence[float] = (0.5, 0.005),
                 lifetime: float | Sequence[float] = (20.0, 200.0), n_steps: int = 40_000,
                 tol: float = 1e-4, init: str | np.ndarray = "uniform", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536,
                 edge_storage: str = "adjacency"):
        self.n_units = n_units
        self.dim = dim
        self.periods = periods
        self.lam = lam
        self.epsilon = epsilon
        self.lifetime = lifetime
        self.n_steps = n_steps
        self.tol = tol
        self.init = init
        self.random_state = random_state
        self.arch = arch
        self.kernel_mode = kernel_mode
        self.chunk_size = chunk_size
        self.edge_storage = edge_storage

    def _validate_params(self) -> None:
        super()._validate_params()
        check_choice(self.edge_storage, "edge_storage", EDGE_STORAGES)
        if self.n_units < 2:
            raise ConfigError("n_units", f"must be >= 2, got {self.n_units!r}")
        if self.edge_storage == "dense" and self.n_units > MAX_DENSE_UNITS:
            raise ConfigError("n_units", f"must be in [2, {MAX_DENSE_UNITS}] with edge_storage='dense' "
                                         f"(a dense edge-age matrix), got {self.n_units!r}")
        self.lifetime_schedule_ = check_schedule(self.lifetime, "lifetime", self.n_steps)

    lifetime_schedule = renamed("lifetime_schedule_", "lifetime_schedule")

    def _setup_graph(self) -> None:
        self._graph = (DenseEdges if self.edge_storage == "dense" else AdjacencySlots)(self.n_units)

    def _lifetimes(self, t0: int, n: int) -> np.ndarray:
        return self.lifetime_schedule_.values(t0, t0 + n)

    # ---------------------------------------------------------------- graph
    def _edge_list(self) -> np.ndarray:
        """(E, 3) int64 rows (i, j, age), i < j, sorted."""
        self._check_fitted()
        return self._graph.to_numpy()

    @property
    def edges_(self) -> np.ndarray:
        return self._edge_list()[:, :2].copy()

    @property
    def edge_ages_(self) -> np.ndarray:
        return self._edge_list()[:, 2].copy()

    @property
    def graph_nbytes_(self) -> int:
        """Bytes the edge storage holds now (slots: N (8 S + 4); dense: 4 N^2)."""
        self._check_fitted()
        return int(self._graph.nbytes)

    def to_sparse(self, weighted: bool = True):
        """Symmetric scipy.sparse CSR adjacency (entries: edge lengths, or 1)."""
        return to_sparse(self.edges_, self.n_units, self.cluster_centers_ if weighted else None)

    def to_networkx(self):
        """A networkx.Graph with node attribute ``pos`` and edge attribute ``weight`` (length)."""
        return to_networkx(self.edges_, self.n_units, self.cluster_centers_)

    def topographic_error(self, X: np.ndarray) -> float:
        """Fraction of samples whose nearest and second nearest units are not joined by an edge."""
        x = self._check_X(X)
        return graph_topographic_error(self.cluster_centers_, self.edges_, x)

    # ---------------------------------------------------------- persistence
    def get_state(self) -> dict[str, Any]:
        """As :class:`NeuralGas`, with ``edge_list``: (E, 3) rows (i, j, age), i < j."""
        state = super().get_state()
        state["edge_list"] = self._edge_list()
        return state

    def set_state(self, state: dict[str, Any], source=None) -> None:
        """Restore :meth:`get_state`'s output; a dense ``edge_age`` matrix (age + 1, the
        format before the adjacency slots) is read too."""
        super().set_state(state, source)
        if "edge_list" in state:
            try:
                edges = check_edge_list(state["edge_list"], self.n_units)
            except ValueError as err:
                raise ConfigError("edge_list", str(err)) from None
        elif "edge_age" in state:
            age = np.asarray(state["edge_age"], np.int64)
            if age.shape != (self.n_units, self.n_units):
                raise ConfigError("edge_age", f"must have shape {(self.n_units,) * 2}, got {age.shape}")
            edges = edge_list_from_dense(age)
        else:
            edges = np.zeros((0, 3), np.int64)
        self._graph.from_numpy(edges)
