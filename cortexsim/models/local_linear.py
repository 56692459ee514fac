"""Local linear maps on a neural gas (Martinetz, Ritter & Schulten 1990).

Each unit ``s`` of a neural gas over the input space holds, besides its
prototype ``w_s``, an output vector ``theta_s`` and a Jacobian
``A_s = d theta / d x``, so that near ``w_s`` the map is linear (Schulten & Zeller eqs. [2],
[3]):

    y(x) ~= theta_s + A_s (x - w_s).

The prototypes follow the neural gas rule (:class:`cortexsim.models.neural_gas.NeuralGas`,
Schulten & Zeller's Voronoi cells); the outputs learn by error correction from
observations, with *cooperation*: the correction of the winner spills over to
other units with weight ``h_k = exp(-d_k / lambda_c(t))``, ``d_k`` the unit's
rank (neural gas) or its distance in the competitive-Hebbian graph, and
``lambda_c`` shrinking so that at the end units learn alone (Schulten & Zeller,
"Topology Representing Network Algorithm for Visuo-Motor Control"):

    theta_k <- theta_k + eps_theta(t) h_k (y0 - theta_k - A_k (x0 - w_k))          (Widrow-Hoff)
    A_k     <- A_k + eps_A(t) h_k (dy - A_k dx) dx^T / |dx|^2                       (Widrow-Hoff)

for an observed pair ``(x0, y0)`` (output ``y0`` produced input ``x0``) and an
observed displacement ``(dx, dy)``.  With exact displacements of a linear
plant ``x = B y + c`` the second rule converges to ``B^{-1}``.

Optionally (``aux_dim = E > 0``) each unit holds a further 1-D output, e.g. the
gripper roll for grasping (Sarkar & Schulten 1995): :mod:`.local_linear_aux`.

The rules themselves are :mod:`.local_maps` (numpy, trial by trial: :meth:`learn`)
and, for :meth:`fit` and :meth:`partial_fit` with rank cooperation, the Taichi kernel
:mod:`cortexsim.kernels.local_linear` run by :mod:`.local_map_training`: the
implementation :class:`cortexsim.NeuralGasRegressor` trains with.

As a scikit-learn regressor, :meth:`LocalLinearMap.fit` learns y(x) from pairs
(X, y): the first rule with (x0, y0) = (x, y), then the second with each unit's
own displacement (dx, dy) = (x - w_k, y - theta_k), i.e. the normalised
Widrow-Hoff rule on the local linear prediction error of eq. [2], followed by a
neural gas step towards x (and each theta_k shifted by A_k dw_k as w_k moves).
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from ..errors import ConfigError
from ..schedules import ExponentialSchedule
from ..validation import (check_array, check_choice, check_init, check_int, check_number, check_optional_int,
                          check_schedule, check_seed)
from .local_linear_aux import AuxiliaryOutput
from .local_linear_state import LocalLinearState
from .local_map_training import LocalMapSchedules, train_local_maps
from .local_maps import (H_CUTOFF, correct_jacobians, correct_outputs, local_predictions, rank_weights,
                         shift_outputs)
from .neural_gas import NeuralGas
from .persist import Persistent
from .trn import TopologyRepresentingNetwork

COOPERATION = ("rank", "graph", "none")

# cooperation="none" in the kernel: a range so short that only the winner has weight >= H_CUTOFF
WINNER_ONLY_RANGE = 1e-6


class LocalLinearMap(LocalLinearState, AuxiliaryOutput, RegressorMixin, Persistent, BaseEstimator):
    """Neural gas prototypes with per-unit output vectors and Jacobians.

    Parameters
    ----------
    n_units : N (Schulten & Zeller's controller uses 200).
    in_dim, out_dim : D (input, e.g. the 4 camera coordinates) and M (output, e.g. pressures);
        None: from the data (or the arrays given to :meth:`initialize`).
    lam, epsilon : the neural gas's rank decay and learning rate for the prototypes
        (numbers or (initial, final) pairs, annealed over ``n_steps``).
    cooperation : ``"rank"`` (neighbours by neural-gas rank), ``"graph"`` (by hops in
        the competitive-Hebbian graph of a topology representing network) or
        ``"none"`` (only the winner learns).
    coop_range : lambda_c, the cooperation range in ranks or hops, (initial, final).
    theta_epsilon, jacobian_epsilon : eps_theta and eps_A of the Widrow-Hoff rules.
    n_steps : t_max of all schedules (learning steps); past it the final values hold.
        :meth:`fit` takes ``n_steps`` steps on rows drawn at random.
    lifetime : edge lifetime of the graph (``cooperation="graph"`` only).
    random_state, arch : seed and Taichi backend of the neural gas.
    aux_dim : E, the number of extra features of the further 1-D output per unit
        (0: no such output).
    aux_epsilon : eps_r, its learning rate (number or (initial, final) pair).
    aux_offset_scale : sigma_r > 0 adds the input offset (x - w_s) / sigma_r to the further
        output's inputs (0: the further output depends on x only through the winner).
    init : initial prototypes of :meth:`fit`: ``"samples"`` (N training inputs) or an (N, D) array.

    Attributes
    ----------
    centers_ : (N, D) the prototypes w_s.  theta_ : (N, M) outputs.  jacobian_ : (N, M, D) A_s.
    aux_theta_, aux_grad_ : (N,) r_s and (N, E [+ D]) c_s (``aux_dim > 0`` only).
    gas_ : the :class:`NeuralGas` (or :class:`TopologyRepresentingNetwork`) of the prototypes.
    coop_schedule_, theta_schedule_, jacobian_schedule_, aux_schedule_ : lambda_c(t) and the rates.
    t_ : learning steps done.  n_features_in_, n_outputs_ : D and M.
    """

    def __init__(self, n_units: int = 200, in_dim: int | None = None, out_dim: int | None = None,
                 lam: float | Sequence[float] = (10.0, 0.5),
                 epsilon: float | Sequence[float] = (0.3, 0.02),
                 cooperation: str = "rank",
                 coop_range: float | Sequence[float] = (10.0, 0.1),
                 theta_epsilon: float | Sequence[float] = (0.8, 0.3),
                 jacobian_epsilon: float | Sequence[float] = (0.8, 0.3),
                 n_steps: int = 1000, lifetime: float | Sequence[float] = (20.0, 100.0),
                 random_state: int | None = 0, arch: str | None = None, aux_dim: int = 0,
                 aux_epsilon: float | Sequence[float] = (0.5, 0.05), aux_offset_scale: float = 0.0,
                 init: str | np.ndarray = "samples"):
        self.n_units = n_units
        self.in_dim = in_dim
        self.out_dim = out_dim
        self.lam = lam
        self.epsilon = epsilon
        self.cooperation = cooperation
        self.coop_range = coop_range
        self.theta_epsilon = theta_epsilon
        self.jacobian_epsilon = jacobian_epsilon
        self.n_steps = n_steps
        self.lifetime = lifetime
        self.random_state = random_state
        self.arch = arch
        self.aux_dim = aux_dim
        self.aux_epsilon = aux_epsilon
        self.aux_offset_scale = aux_offset_scale
        self.init = init

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    def __sklearn_is_fitted__(self) -> bool:
        return "t_" in self.__dict__

    # ------------------------------------------------------------------ setup
    def _prepare(self, d: int, m: int) -> None:
        """Forget what was learned; check the parameters against D = d inputs and M = m outputs."""
        for key in [k for k in self.__dict__ if k.endswith("_") and not k.startswith("__")]:
            del self.__dict__[key]
        check_choice(self.cooperation, "cooperation", COOPERATION)
        check_int(self.n_units, "n_units", 1)
        for name, value, have in (("in_dim", self.in_dim, d), ("out_dim", self.out_dim, m)):
            if check_optional_int(value, name) not in (None, have):
                raise ConfigError(name, f"is {value} but the data have {have}")
        check_int(self.n_steps, "n_steps", 1)
        check_int(self.aux_dim, "aux_dim", 0)
        sigma_r = check_number(self.aux_offset_scale, "aux_offset_scale", 0.0)
        self.coop_schedule_ = check_schedule(self.coop_range, "coop_range", self.n_steps)
        self.theta_schedule_ = check_schedule(self.theta_epsilon, "theta_epsilon", self.n_steps, high=1.0)
        self.jacobian_schedule_ = check_schedule(self.jacobian_epsilon, "jacobian_epsilon", self.n_steps, high=1.0)
        self.aux_schedule_ = check_schedule(self.aux_epsilon, "aux_epsilon", self.n_steps, high=1.0)
        self.n_features_in_, self.n_outputs_ = d, m
        self._single_output = False  # fit with a 1-D y: predict returns (n,)
        # Inputs of the further output: the E features, then (if sigma_r > 0) the D offsets.
        self._aux_width = self.aux_dim + (d if sigma_r > 0 else 0)

    def _new_gas(self, centers: np.ndarray | str) -> NeuralGas:
        seed = 0 if self.random_state is None else self.random_state
        kw = dict(n_units=self.n_units, dim=self.n_features_in_, lam=self.lam, epsilon=self.epsilon,
                  n_steps=self.n_steps, random_state=seed, arch=self.arch, init=centers)
        if self.cooperation == "graph":
            return TopologyRepresentingNetwork(lifetime=self.lifetime, **kw)
        return NeuralGas(**kw)

    def initialize(self, centers: np.ndarray, theta: np.ndarray, jacobian: np.ndarray,
                   aux: float | np.ndarray = 0.0) -> "LocalLinearMap":
        """Set the initial entries: prototypes (N, D), outputs (N, M) or (M,), Jacobians (N, M, D) or
        (M, D), and (``aux_dim > 0``) the further output r_s, (N,) or a number (its gradients c_s start at 0)."""
        c = np.asarray(centers, np.float64)
        jac0 = np.asarray(jacobian, np.float64)
        d = self.in_dim if self.in_dim is not None else (c.shape[-1] if c.ndim else 0)
        m = self.out_dim if self.out_dim is not None else (jac0.shape[-2] if jac0.ndim >= 2 else 0)
        self._prepare(d, m)
        if c.shape != (self.n_units, d):
            raise ConfigError("centers", f"must have shape {(self.n_units, d)}, got {c.shape}")
        th = np.broadcast_to(np.asarray(theta, np.float64), (self.n_units, m)).copy()
        jac = np.broadcast_to(jac0, (self.n_units, m, d)).copy()
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(th)) and np.all(np.isfinite(jac))):
            raise ConfigError("initialize", "initial entries must be finite")
        self.gas_ = self._new_gas(c).initialize()
        self.theta_, self.jacobian_ = th, jac
        if self.aux_dim:
            r = np.broadcast_to(np.asarray(aux, np.float64), (self.n_units,)).copy()
            if not np.all(np.isfinite(r)):
                raise ConfigError("initialize", "initial entries must be finite")
            self.aux_theta_, self.aux_grad_ = r, np.zeros((self.n_units, self._aux_width))
        self._centers = self.gas_.cluster_centers_.astype(np.float64)
        self.t_ = 0
        return self

    def _check_ready(self) -> None:
        check_is_fitted(self)

    @property
    def centers_(self) -> np.ndarray:
        """The prototypes w_s, (N, D) (a copy)."""
        self._check_ready()
        return self._centers.copy()

    # ------------------------------------------------------- the estimator
    def _check_Xy(self, X, y) -> tuple[np.ndarray, np.ndarray, bool]:
        """X as (n, D), y as (n, M) float64 arrays, and whether y was 1-D."""
        if y is None:
            raise ConfigError("y", "requires y to be passed, but the target y is None")
        check_seed(self.random_state)  # it draws the initial prototypes and the rows
        fitted = self.__sklearn_is_fitted__()
        x = check_array(X, n_features=self.n_features_in_ if fitted else None, dtype=np.float64)
        try:
            y = np.asarray(y)
        except (TypeError, ValueError):
            raise ConfigError("y", "must be a 1-D or 2-D array of real numbers") from None
        y2 = check_array(y[:, None] if y.ndim == 1 else y, "y", self.n_outputs_ if fitted else None,
                         dtype=np.float64)
        if y2.shape[0] != x.shape[0]:
            raise ConfigError("y", f"has {y2.shape[0]} rows but X has {x.shape[0]}")
        return x, y2, y.ndim == 1

    def _start_from(self, x: np.ndarray, y: np.ndarray, single_output: bool) -> None:
        """:meth:`initialize` from data: prototypes ``init`` (or N rows of x), outputs mean(y), A = 0."""
        if isinstance(self.init, str):
            check_init(self.init, ("samples",), self.n_units)
            rng = np.random.default_rng([0 if self.random_state is None else self.random_state, 1])
            centers = x[rng.choice(x.shape[0], self.n_units, replace=x.shape[0] < self.n_units)]
        else:
            centers = check_init(self.init, ("samples",), self.n_units, x.shape[1])
        self.initialize(centers, y.mean(axis=0), np.zeros((y.shape[1], x.shape[1])))
        self._single_output = bool(single_output)

    def fit(self, X: np.ndarray, y: np.ndarray) -> "LocalLinearMap":
        """Initialise from (X, y), then ``n_steps`` learning steps on rows drawn at random (returns self)."""
        x, y2, single = self._check_Xy(X, y)
        self._start_from(x, y2, single)
        rows = np.random.default_rng([0 if self.random_state is None else self.random_state, 0]).integers(
            0, x.shape[0], self.n_steps)
        self._learn_rows(x[rows], y2[rows])
        return self

    def partial_fit(self, X: np.ndarray, y: np.ndarray) -> "LocalLinearMap":
        """One learning step per row of (X, y), in order (the first call initialises from them)."""
        x, y2, single = self._check_Xy(X, y)
        if not self.__sklearn_is_fitted__():
            self._start_from(x, y2, single)
        self._learn_rows(x, y2)
        return self

    def _learn_rows(self, x: np.ndarray, y: np.ndarray) -> None:
        """One fit step per row: the Taichi kernel (rank or no cooperation), else step by step in numpy."""
        if self.cooperation == "graph":
            for xk, yk in zip(x, y):
                self._learn_pair(xk, yk)
                self.adapt_prototypes(xk)
                self.t_ += 1
            return
        gas = self.gas_
        coop = self.coop_schedule_ if self.cooperation == "rank" else ExponentialSchedule(
            WINNER_ONLY_RANGE, WINNER_ONLY_RANGE, self.n_steps)
        schedules = LocalMapSchedules(coop, self.theta_schedule_, self.jacobian_schedule_, gas.lam_schedule_,
                                      gas.epsilon_schedule_, normalise=True, delta=0.0, tol=gas.tol)
        w, theta, jac = train_local_maps(self._centers, self.theta_, self.jacobian_, x, y, schedules, self.t_,
                                         arch=self.arch, t0_gas=gas.t_)
        gas.cluster_centers_ = w
        gas.t_ += x.shape[0]
        self.theta_, self.jacobian_ = theta.astype(np.float64), jac.astype(np.float64)
        self._centers = gas.cluster_centers_.astype(np.float64)
        self.t_ += x.shape[0]

    def _learn_pair(self, x: np.ndarray, y: np.ndarray) -> None:
        """The Widrow-Hoff rules of the module docstring for the observed pair (x, y), A_k with
        each unit's displacement (x - w_k, y - theta_k) (fits eq. [2] around every w_k)."""
        t = self.t_
        h = self.neighbourhood(x, float(self.coop_schedule_.values(t, t + 1)[0]))
        k = np.nonzero(h)[0]
        correct_outputs(self.theta_, self.jacobian_, self._centers, k, h[k], x, y,
                        float(self.theta_schedule_.values(t, t + 1)[0]))
        err = y - local_predictions(self.theta_, self.jacobian_, self._centers, k, x)
        correct_jacobians(self.jacobian_, k, h[k], x - self._centers[k], err,
                          float(self.jacobian_schedule_.values(t, t + 1)[0]))

    # ---------------------------------------------------------------- queries
    def nearest(self, x: np.ndarray, k: int = 1) -> np.ndarray:
        """Indices of the k units nearest to x, nearest first."""
        self._check_ready()
        d = np.sum((self._centers - np.asarray(x, np.float64)) ** 2, axis=1)
        if k == 1:
            return np.array([int(np.argmin(d))])
        idx = np.argpartition(d, k - 1)[:k]
        return idx[np.argsort(d[idx])]

    def predict(self, X: np.ndarray, n_average: int = 1) -> np.ndarray:
        """``theta_s + A_s (x - w_s)`` of the winner (eq. [2]) for each row of X, (n, M) (or (n,)
        after fitting a 1-D y); or the mean over the ``n_average`` nearest units' linear
        predictions (Schulten & Zeller's averaging of the motor response).

        A 1-D ``X`` is one sample, returned as (M,): deprecated, pass ``X[None, :]``.
        """
        if isinstance(X, np.ndarray) and X.ndim == 1:
            warnings.warn("predict(x) of one 1-D sample is deprecated; use predict(x[None, :])[0]",
                          DeprecationWarning, stacklevel=2)
            return self._predict_one(X, n_average)
        self._check_ready()
        x = check_array(X, n_features=self.n_features_in_, dtype=np.float64)
        out = np.stack([self._predict_one(row, n_average) for row in x])
        return out[:, 0] if self._single_output else out

    def _predict_one(self, x: np.ndarray, n_average: int) -> np.ndarray:
        idx = self.nearest(x, n_average)
        return local_predictions(self.theta_, self.jacobian_, self._centers, idx, np.asarray(x, np.float64)).mean(axis=0)

    def local_jacobian(self, x: np.ndarray, n_average: int = 1) -> np.ndarray:
        """``A_s`` of the winner (or the mean over the ``n_average`` nearest), (M, D)."""
        return self.jacobian_[self.nearest(x, n_average)].mean(axis=0)

    def neighbourhood(self, x: np.ndarray, coop_range: float) -> np.ndarray:
        """Cooperation weights h_k for stimulus x: exp(-rank/lambda_c) or exp(-hops/lambda_c)."""
        self._check_ready()
        x = np.asarray(x, np.float64)
        if self.cooperation == "rank":
            return rank_weights(self._centers, x, coop_range)
        winner = int(self.nearest(x)[0])
        if self.cooperation == "none":
            h = np.zeros(self.n_units)
            h[winner] = 1.0
            return h
        h = np.exp(-self._graph_hops(winner) / coop_range)
        h[h < H_CUTOFF] = 0.0
        return h

    def _graph_hops(self, source: int) -> np.ndarray:
        from scipy.sparse.csgraph import shortest_path

        graph = self.gas_.to_sparse(weighted=False)
        # Units not connected to the winner are infinitely far: they do not learn.
        return shortest_path(graph, directed=False, unweighted=True, indices=source)

    # --------------------------------------------------------------- learning
    def adapt_prototypes(self, x: np.ndarray) -> None:
        """One neural gas step towards the input x (the target of a trial).

        Each unit's output is shifted by ``A_k dw_k`` as its prototype moves by
        ``dw_k``, so that the local linear map it represents stays where it was.
        """
        self._check_ready()
        self.gas_.partial_fit(np.asarray(x, np.float32)[None, :])
        new = self.gas_.cluster_centers_.astype(np.float64)
        shift_outputs(self.theta_, self.jacobian_, new - self._centers)
        self._centers = new

    def learn(self, x: np.ndarray, x0: np.ndarray | None = None, y0: np.ndarray | None = None,
              dx: np.ndarray | None = None, dy: np.ndarray | None = None, adapt: bool = True,
              advance: bool = True, coop_range: float | None = None, rate_floor: float = 0.0,
              aux_features: np.ndarray | None = None, aux_target: float | None = None) -> np.ndarray:
        """One learning step for stimulus x (it picks the winner and the neighbourhood).

        ``(x0, y0)``: an observed input/output pair (output y0 led to input x0),
        corrects theta.  ``(dx, dy)``: an observed displacement, corrects the
        Jacobians.  Either may be None (e.g. when the camera lost the gripper).
        ``adapt``: also move the prototypes one neural gas step towards x.
        ``advance``: count this as a learning step (the schedules advance); pass
        False for extra observations within the same trial.
        ``coop_range``: use this lambda_c instead of the schedule's (e.g. a fixed
        range for continued learning after training, when a drift moves all units alike).
        ``rate_floor``: eps_theta and eps_A are at least this (continued learning).
        ``(aux_features, aux_target)``: an observed pair (features e0, further output r0)
        for the further 1-D output (``aux_dim > 0``), learned with the same weights h.
        Returns the cooperation weights h used.
        """
        self._check_ready()
        x = np.asarray(x, np.float64)
        t = self.t_
        lam_c = float(self.coop_schedule_.values(t, t + 1)[0]) if coop_range is None else float(coop_range)
        eps_t = max(float(self.theta_schedule_.values(t, t + 1)[0]), rate_floor)
        eps_a = max(float(self.jacobian_schedule_.values(t, t + 1)[0]), rate_floor)
        h = self.neighbourhood(x, lam_c)
        k = np.nonzero(h)[0]
        hk = h[k]
        if dx is not None and dy is not None:
            dx, dy = np.asarray(dx, np.float64), np.asarray(dy, np.float64)
            n2 = float(dx @ dx)
            if n2 > 0 and np.all(np.isfinite(dx)) and np.all(np.isfinite(dy)):
                err = dy - self.jacobian_[k] @ dx                       # (K, M)
                correct_jacobians(self.jacobian_, k, hk, dx, err, eps_a)
        if x0 is not None and y0 is not None:
            x0, y0 = np.asarray(x0, np.float64), np.asarray(y0, np.float64)
            if np.all(np.isfinite(x0)) and np.all(np.isfinite(y0)):
                correct_outputs(self.theta_, self.jacobian_, self._centers, k, hk, x0, y0, eps_t)
        if aux_features is not None and aux_target is not None:
            xa = x if x0 is None else np.asarray(x0, np.float64)
            eps_r = max(float(self.aux_schedule_.values(t, t + 1)[0]), rate_floor)
            self._learn_aux(k, hk, xa, aux_features, aux_target, eps_r)
        if adapt:
            self.adapt_prototypes(x)
        if advance:
            self.t_ += 1
        return h
