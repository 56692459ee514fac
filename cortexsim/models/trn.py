"""Topology representing network: neural gas + competitive Hebbian rule
(Martinetz & Schulten 1994)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError
from ..graph.delaunay import graph_topographic_error
from ..graph.edges import to_networkx, to_sparse
from ..validation import check_schedule
from .compat import renamed
from .neural_gas import NeuralGas

# The edge ages are a dense (N, N) int32 matrix: 256 MiB at this size.
MAX_UNITS = 8192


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
    _device_attrs = ("_w", "_age")
    algorithm = "online"  # not parameters: the competitive Hebbian rule needs the online steps
    n_epochs = 1

    def __init__(self, n_units: int = 200, dim: int | None = None,
                 periods: Sequence[float | None] | None = None,
                 lam: float | Sequence[float] = (10.0, 0.01),
                 epsilon: float | Sequence[float] = (0.5, 0.005),
                 lifetime: float | Sequence[float] = (20.0, 200.0), n_steps: int = 40_000,
                 tol: float = 1e-4, init: str | np.ndarray = "uniform", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536):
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

    def _validate_params(self) -> None:
        super()._validate_params()
        if not 2 <= self.n_units <= MAX_UNITS:
            raise ConfigError("n_units", f"must be in [2, {MAX_UNITS}] (dense edge-age matrix), got {self.n_units!r}")
        self.lifetime_schedule_ = check_schedule(self.lifetime, "lifetime", self.n_steps)

    lifetime_schedule = renamed("lifetime_schedule_", "lifetime_schedule")

    def _setup_graph(self) -> None:
        import taichi as ti

        self._age = ti.ndarray(ti.i32, shape=(self.n_units, self.n_units))
        self._age.from_numpy(np.zeros((self.n_units, self.n_units), np.int32))

    def _lifetimes(self, t0: int, n: int) -> np.ndarray:
        return self.lifetime_schedule_.values(t0, t0 + n)

    # ---------------------------------------------------------------- graph
    def _age_matrix(self) -> np.ndarray:
        self._check_fitted()
        return self._age.to_numpy()

    @property
    def edges_(self) -> np.ndarray:
        a = self._age_matrix()
        return np.argwhere(np.triu(a > 0, 1)).astype(np.int64)

    @property
    def edge_ages_(self) -> np.ndarray:
        a = self._age_matrix()
        i, j = np.nonzero(np.triu(a > 0, 1))
        return (a[i, j] - 1).astype(np.int64)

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
        state = super().get_state()
        state["edge_age"] = self._age_matrix()
        return state

    def set_state(self, state: dict[str, Any], source=None) -> None:
        super().set_state(state, source)
        age = np.asarray(state.get("edge_age", np.zeros((self.n_units,) * 2)), np.int32)
        if age.shape != (self.n_units, self.n_units):
            raise ConfigError("edge_age", f"must have shape {(self.n_units,) * 2}, got {age.shape}")
        self._age.from_numpy(np.ascontiguousarray(age))
