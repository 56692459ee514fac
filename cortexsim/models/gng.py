"""Growing neural gas (Fritzke 1995): a topology representing network that
grows its units instead of annealing a fixed set.

Each step, for stimulus v with nearest unit s1 and second nearest s2:

    age(s1, n) += 1 for every edge of s1;  E_s1 += ||v - w_s1||^2
    w_s1 += eps_b (v - w_s1);  w_n += eps_n (v - w_n) for the neighbours n of s1
    connect s1-s2 with age 0 (the competitive Hebbian rule, as in the TRN)
    remove edges older than max_age, then units left without an edge
    every ``insert_every`` steps: a new unit r halfway between the unit q of
        largest error and its neighbour f of largest error; edge q-f replaced
        by q-r, r-f; E_q, E_f *= alpha; E_r = E_q
    all errors *= decay

GNG grows one unit at a time and removes units, so its state changes shape
between steps; it runs in numpy with the winner search vectorised over the
units (about 20-40 us a step for a few hundred units), not in a Taichi kernel.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from sklearn.base import ClusterMixin

from ..errors import ConfigError
from ..features.base import ArraySource, StimulusSource
from ..graph.edges import to_networkx, to_sparse
from ..memory import check_map_memory
from ..validation import check_int, check_number, check_optional_int, check_periods, check_seed
from .online import OnlineModel


class _HostWeights:
    """The weights live in numpy; this gives them the ndarray face OnlineModel uses."""

    def __init__(self, w: np.ndarray):
        self.array = w

    def from_numpy(self, w: np.ndarray) -> None:
        self.array[...] = w

    def to_numpy(self) -> np.ndarray:
        return self.array.copy()


class GrowingNeuralGas(ClusterMixin, OnlineModel):
    """Growing neural gas with the sklearn-like face of :class:`cortexsim.NeuralGas`.

    Parameters
    ----------
    max_units : the network stops growing at this size.
    insert_every : lambda, steps between insertions (Fritzke 1995: 100).
    eps_b, eps_n : learning rates of the winner and of its neighbours (0.2, 0.006).
    max_age : edges older than this are removed (50).
    alpha : error reduction of q and f at an insertion (0.5).
    decay : per-step factor of every error (0.995).
    n_steps : online steps of :meth:`fit`.
    random_state, dim, periods, chunk_size : as :class:`cortexsim.NeuralGas`.

    Attributes
    ----------
    cluster_centers_ : (n_units_, D) float32, the active units' prototypes.
    edges_ : (E, 2) int64 edges between rows of ``cluster_centers_``.
    labels_ : nearest unit of each training row (after :meth:`fit` on an array).
    n_units_, t_, seed_, n_features_in_ : units now, steps done, the random seed used, D.
    """

    _kind = "growing_neural_gas"

    def __init__(self, max_units: int = 100, insert_every: int = 100, eps_b: float = 0.2,
                 eps_n: float = 0.006, max_age: int = 50, alpha: float = 0.5, decay: float = 0.995,
                 n_steps: int = 20_000, dim: int | None = None,
                 periods: Sequence[float | None] | None = None, random_state: int | None = None,
                 chunk_size: int = 4096):
        self.max_units = max_units
        self.insert_every = insert_every
        self.eps_b = eps_b
        self.eps_n = eps_n
        self.max_age = max_age
        self.alpha = alpha
        self.decay = decay
        self.n_steps = n_steps
        self.dim = dim
        self.periods = periods
        self.random_state = random_state
        self.chunk_size = chunk_size

    # ----------------------------------------------------------------- setup
    def _validate_params(self) -> None:
        check_int(self.max_units, "max_units", 2)
        check_int(self.insert_every, "insert_every", 1)
        check_number(self.eps_b, "eps_b", 0.0, 1.0, low_open=True)
        check_number(self.eps_n, "eps_n", 0.0, 1.0, low_open=True)
        check_int(self.max_age, "max_age", 1)
        check_number(self.alpha, "alpha", 0.0, 1.0, low_open=True)
        check_number(self.decay, "decay", 0.0, 1.0, low_open=True)
        check_int(self.n_steps, "n_steps", 1)
        check_int(self.chunk_size, "chunk_size", 1)
        check_optional_int(self.dim, "dim")
        if check_periods(self.periods) is not None and any(self.periods):
            raise ConfigError("periods", "growing neural gas does not support periodic dimensions")
        check_seed(self.random_state)

    def _setup(self, source: StimulusSource) -> None:
        d = self._resolve_input(source)
        if any(self._periods):
            raise ConfigError("periods", "growing neural gas does not support periodic dimensions")
        m = self.max_units
        # float64 weights and a dense (m, m) int64 age matrix, all in numpy
        check_map_memory("max_units", f"{m} units", m, d, "cpu", n_edges_matrix=m, edge_bytes=8)
        self._w = _HostWeights(np.zeros((m, d), np.float64))
        self._active = np.zeros(m, bool)
        self._error = np.zeros(m, np.float64)
        self._age = np.full((m, m), -1, np.int64)  # -1: no edge

    def _initial_weights(self, source: StimulusSource) -> np.ndarray:
        """Two units at two stimuli (Fritzke 1995), the rest unused."""
        rng = np.random.default_rng([self.seed_, 1])
        w = np.zeros_like(self._w.array)
        w[:2] = source.sample(2, rng)
        self._active[:] = False
        self._active[:2] = True
        self._error[:] = 0.0
        self._age[:] = -1
        return w

    # --------------------------------------------------------------- training
    def _present(self, x: np.ndarray, t0: int) -> None:
        w, act, err, age = self._w.array, self._active, self._error, self._age
        for k in range(x.shape[0]):
            v = x[k].astype(np.float64)
            idx = np.flatnonzero(act)
            d2 = ((w[idx] - v) ** 2).sum(axis=1)
            two = np.argpartition(d2, 1)[:2] if idx.size > 2 else np.argsort(d2)[:2]
            if d2[two[1]] < d2[two[0]]:
                two = two[::-1]
            s1, s2 = idx[two[0]], idx[two[1]]
            nbrs = np.flatnonzero(age[s1] >= 0)
            age[s1, nbrs] += 1
            age[nbrs, s1] += 1
            err[s1] += d2[two[0]]
            w[s1] += self.eps_b * (v - w[s1])
            w[nbrs] += self.eps_n * (v - w[nbrs])
            age[s1, s2] = age[s2, s1] = 0
            old = np.flatnonzero(age[s1] > self.max_age)
            if old.size:
                age[s1, old] = age[old, s1] = -1
                for u in np.append(old, s1):  # units left without an edge go
                    if not (age[u] >= 0).any():
                        act[u] = False
                        err[u] = 0.0
            t = t0 + k + 1
            if t % self.insert_every == 0 and act.sum() < self.max_units:
                self._insert()
            err *= self.decay

    def _insert(self) -> None:
        w, act, err, age = self._w.array, self._active, self._error, self._age
        q = int(np.argmax(np.where(act, err, -np.inf)))
        nq = np.flatnonzero(age[q] >= 0)
        if nq.size == 0:
            return
        f = int(nq[np.argmax(err[nq])])
        r = int(np.flatnonzero(~act)[0])
        w[r] = 0.5 * (w[q] + w[f])
        act[r] = True
        age[q, f] = age[f, q] = -1
        age[q, r] = age[r, q] = 0
        age[f, r] = age[r, f] = 0
        err[q] *= self.alpha
        err[f] *= self.alpha
        err[r] = err[q]

    # ---------------------------------------------------------------- results
    def _compact(self) -> tuple[np.ndarray, np.ndarray]:
        """Active unit indices and the map old index -> position among them."""
        self._check_fitted()
        idx = np.flatnonzero(self._active)
        pos = np.full(self.max_units, -1)
        pos[idx] = np.arange(idx.size)
        return idx, pos

    @property
    def n_units_(self) -> int:
        """The number of units now."""
        self._check_fitted()
        return int(self._active.sum())

    @property
    def cluster_centers_(self) -> np.ndarray:
        idx, _ = self._compact()
        return self._w.array[idx].astype(np.float32)

    @property
    def edges_(self) -> np.ndarray:
        """(E, 2) edges between the rows of ``cluster_centers_``, i < j, sorted."""
        idx, pos = self._compact()
        i, j = np.nonzero(np.triu(self._age >= 0, 1))
        e = np.stack([pos[i], pos[j]], axis=1)
        return e[np.lexsort((e[:, 1], e[:, 0]))].astype(np.int64)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Row of ``cluster_centers_`` nearest to each sample."""
        # checked as float32, as the training data are: larger numbers would overflow the distances
        x = self._check_X(X).astype(np.float64)
        c = self.cluster_centers_.astype(np.float64)
        return np.argmin(((x[:, None, :] - c[None]) ** 2).sum(-1), axis=1)

    def quantization_error(self, X: np.ndarray) -> float:
        """Mean distance ||v - w_s|| between each sample and its nearest unit."""
        x = self._check_X(X).astype(np.float64)
        c = self.cluster_centers_.astype(np.float64)
        return float(np.sqrt(((x[:, None, :] - c[None]) ** 2).sum(-1).min(axis=1)).mean())

    def to_sparse(self, weighted: bool = True):
        """Symmetric scipy.sparse CSR adjacency of the edges (entries: edge lengths, or 1)."""
        return to_sparse(self.edges_, self.n_units_, self.cluster_centers_ if weighted else None)

    def to_networkx(self):
        """A networkx.Graph with node attribute ``pos`` and edge attribute ``weight`` (length)."""
        return to_networkx(self.edges_, self.n_units_, self.cluster_centers_)

    # ------------------------------------------------------------ persistence
    def get_state(self) -> dict[str, Any]:
        self._check_fitted()
        return {"weights": self._w.to_numpy(), "active": self._active.copy(), "error": self._error.copy(),
                "age": self._age.copy(), "t": int(self.t_), "seed": int(self.seed_), "kind": self._kind}

    def set_state(self, state: dict[str, Any], source: StimulusSource | None = None) -> None:
        """Restore :meth:`get_state`'s output."""
        w = np.asarray(state["weights"], np.float64)
        self._reset()
        if w.ndim != 2 or w.shape[0] != self.max_units:
            raise ConfigError("weights", f"has shape {w.shape}; this network has max_units={self.max_units}")
        self.seed_ = int(state["seed"])
        self._setup(source if source is not None else ArraySource(w.astype(np.float32)))
        self._w.from_numpy(w)
        self._active[:] = np.asarray(state["active"], bool)
        self._error[:] = state["error"]
        self._age[:] = state["age"]
        self.t_ = int(state["t"])
