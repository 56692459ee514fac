"""Regression by a neural gas with local linear maps (Martinetz, Berkovich & Schulten 1993).

The input space is split among N units with prototypes w_s; unit s answers
with its own linear map (Schulten & Zeller eq. [2]),

    y(x) = theta_s + A_s (x - w_s),   s = argmin_i |x - w_i|   (eq. [1], the Voronoi cell),

and the outputs theta_s and Jacobians A_s learn online with the neural gas's
soft-max rank weighting h_k = exp(-k / lambda_c(t)), k the unit's rank in
distance to the training input (:mod:`cortexsim.kernels.local_linear`, the rule
shared with :class:`cortexsim.models.local_linear.LocalLinearMap`).  The 1993
paper predicted the Mackey-Glass series this way ("neural gas + local linear
mappings"), and ``figures/fig_mackey_glass.py`` repeats that comparison.

``partition`` picks how the prototypes are placed: ``"neural_gas"`` moves them
with the neural gas rule during the same online run; ``"kmeans"`` (scikit-learn's
k-means) and ``"som"`` (a cortexsim Kohonen sheet, eqs. [7]-[10]) place them first,
and the same output rule then learns on fixed prototypes.  ``refine=True`` adds a
final weighted least-squares solution of the local maps (:mod:`.local_map_refine`):
not part of the 1993 method, but what its online rule converges to.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from ..errors import ConfigError
from ..validation import (check_arch, check_array, check_choice, check_int, check_number, check_schedule,
                          check_seed)
from .local_map_refine import nearest_units, refine_local_maps
from .local_map_training import ENGINES, LocalMapSchedules, train_local_maps

PARTITIONS = ("neural_gas", "kmeans", "som")
JACOBIAN_RULES = ("normalised", "gradient")


def sheet_shape(n_units: int) -> tuple[int, int]:
    """The most nearly square (H, W) with H W = N, H <= W (a SOM partition of N units)."""
    h = int(math.isqrt(n_units))
    while n_units % h:
        h -= 1
    return h, n_units // h


class NeuralGasRegressor(RegressorMixin, BaseEstimator):
    """Neural gas + local linear maps as a scikit-learn regressor (multi-output y allowed).

    Parameters
    ----------
    n_units : N, the number of units (local maps).
    partition : ``"neural_gas"``, ``"kmeans"`` or ``"som"`` (module docstring).
    n_steps : online steps t_max (rows drawn at random with replacement).
    lam, epsilon : the neural gas's rank decay and rate, (initial, final), annealed
        exponentially (``partition="neural_gas"`` only; Martinetz et al.'s 10 -> 0.01, 0.5 -> 0.005).
    coop_range : lambda_c of the output rule's weights exp(-rank / lambda_c), (initial, final).
    theta_epsilon, jacobian_epsilon : eps_theta and eps_A, (initial, final), in (0, 1].
    jacobian_rule : ``"normalised"`` (step / (|dx|^2 + delta), LocalLinearMap's; scale-free) or
        ``"gradient"`` (step / (1 + delta), the 1993 paper's gradient descent).
    jacobian_delta : delta >= 0 of the Jacobian step's denominator, or ``"auto"``: a quarter of the
        mean squared distance of the training rows to their nearest starting prototype.  With
        delta = 0 the normalised step A += eps h e dx / |dx|^2 is unbounded for a row that falls
        next to a prototype (measured: Jacobians of 1e17 on fixed k-means prototypes); with
        delta ~ r^2 / 4, r the cells' radius, it changes the prediction at a cell's edge by at
        most eps |e|.
    refine : after the online run, solve the weighted least squares of :mod:`.local_map_refine`
        (weights at the final coop_range).
    refine_ridge : its relative ridge on A_s.
    tol : the neural gas's rank cut-off (:class:`cortexsim.NeuralGas`).
    engine : ``"taichi"`` (the kernel) or ``"numpy"`` (the same rule in numpy, for tests and benchmarks).
    random_state, arch : seed (rows, initial prototypes, k-means, SOM) and Taichi backend.

    Attributes
    ----------
    cluster_centers_ : (N, D) prototypes w_s.  theta_ : (N, M) outputs.  jacobian_ : (N, M, D).
    n_features_in_, n_outputs_ : D and M.  t_ : online steps done.  seed_ : the seed used.
    jacobian_delta_ : the delta used.
    """

    def __init__(self, n_units: int = 100, partition: str = "neural_gas", n_steps: int = 50_000,
                 lam: float | Sequence[float] = (10.0, 0.01), epsilon: float | Sequence[float] = (0.5, 0.005),
                 coop_range: float | Sequence[float] = (10.0, 0.1),
                 theta_epsilon: float | Sequence[float] = (0.5, 0.01),
                 jacobian_epsilon: float | Sequence[float] = (0.5, 0.01),
                 jacobian_rule: str = "normalised", jacobian_delta: float | str = "auto", refine: bool = False,
                 refine_ridge: float = 1e-5, tol: float = 1e-4, engine: str = "taichi",
                 random_state: int | None = None, arch: str | None = None):
        self.n_units = n_units
        self.partition = partition
        self.n_steps = n_steps
        self.lam = lam
        self.epsilon = epsilon
        self.coop_range = coop_range
        self.theta_epsilon = theta_epsilon
        self.jacobian_epsilon = jacobian_epsilon
        self.jacobian_rule = jacobian_rule
        self.jacobian_delta = jacobian_delta
        self.refine = refine
        self.refine_ridge = refine_ridge
        self.tol = tol
        self.engine = engine
        self.random_state = random_state
        self.arch = arch

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    def __sklearn_is_fitted__(self) -> bool:
        return "t_" in self.__dict__

    # ------------------------------------------------------------------ setup
    def _schedules(self) -> LocalMapSchedules:
        check_int(self.n_units, "n_units", 1)
        steps = check_int(self.n_steps, "n_steps", 1)
        check_choice(self.partition, "partition", PARTITIONS)
        check_choice(self.jacobian_rule, "jacobian_rule", JACOBIAN_RULES)
        check_choice(self.engine, "engine", ENGINES)
        check_choice(self.refine, "refine", (True, False))
        check_number(self.refine_ridge, "refine_ridge", 0.0)
        tol = check_number(self.tol, "tol", 0.0, 1.0, low_open=True, high_open=True)
        check_arch(self.arch)
        moving = self.partition == "neural_gas"
        return LocalMapSchedules(
            coop_range=check_schedule(self.coop_range, "coop_range", steps),
            theta_epsilon=check_schedule(self.theta_epsilon, "theta_epsilon", steps, high=1.0),
            jacobian_epsilon=check_schedule(self.jacobian_epsilon, "jacobian_epsilon", steps, high=1.0),
            lam=check_schedule(self.lam, "lam", steps),
            epsilon=check_schedule(self.epsilon, "epsilon", steps, high=1.0) if moving else None,
            normalise=self.jacobian_rule == "normalised",
            delta=0.0 if self.jacobian_delta == "auto" else check_number(self.jacobian_delta, "jacobian_delta", 0.0),
            tol=tol)

    def _check_Xy(self, X, y) -> tuple[np.ndarray, np.ndarray, bool]:
        if y is None:
            raise ConfigError("y", "requires y to be passed, but the target y is None")
        x = check_array(X, dtype=np.float64)
        try:
            y = np.asarray(y)
        except (TypeError, ValueError):
            raise ConfigError("y", "must be a 1-D or 2-D array of real numbers") from None
        if y.ndim not in (1, 2):
            raise ConfigError("y", f"must be a 1-D or 2-D array, got shape {y.shape}")
        y2 = check_array(y[:, None] if y.ndim == 1 else y, "y", dtype=np.float64)
        if y2.shape[0] != x.shape[0]:
            raise ConfigError("y", f"has {y2.shape[0]} rows but X has {x.shape[0]}")
        return x, y2, y.ndim == 1

    def _initial_prototypes(self, x: np.ndarray) -> np.ndarray:
        """N training rows (neural gas: its start; moved during training), or k-means / SOM prototypes."""
        if self.partition == "kmeans":
            from sklearn.cluster import KMeans

            if x.shape[0] < self.n_units:
                raise ConfigError("n_units", f"k-means needs at least n_units = {self.n_units} samples, "
                                             f"got {x.shape[0]}")
            km = KMeans(self.n_units, n_init=1, random_state=self.seed_ % (2 ** 32)).fit(x)
            return km.cluster_centers_.astype(np.float64)
        if self.partition == "som":
            from .som import SOM

            som = SOM(shape=sheet_shape(self.n_units), topology="plane", init="random",
                      sigma=(max(sheet_shape(self.n_units)) / 2.0, 0.5), epsilon=(0.5, 0.01),
                      n_steps=self.n_steps, random_state=self.seed_, arch=self.arch).fit(x)
            return som.weights_.reshape(self.n_units, -1).astype(np.float64)
        rng = np.random.default_rng([self.seed_, 1])
        return x[rng.choice(x.shape[0], self.n_units, replace=x.shape[0] < self.n_units)].copy()

    # ------------------------------------------------------- the estimator
    def fit(self, X: np.ndarray, y: np.ndarray) -> "NeuralGasRegressor":
        """Place the prototypes, then ``n_steps`` online steps of the local-map rule (+ ``refine``)."""
        for key in [k for k in self.__dict__ if k.endswith("_") and not k.startswith("__")]:
            del self.__dict__[key]
        schedules = self._schedules()
        seed = check_seed(self.random_state)
        x, y2, single = self._check_Xy(X, y)
        self.seed_ = int(np.random.SeedSequence().entropy % (2 ** 63)) if seed is None else seed
        self.n_features_in_, self.n_outputs_ = x.shape[1], y2.shape[1]
        w = self._initial_prototypes(x)
        theta = np.broadcast_to(y2.mean(axis=0), (self.n_units, y2.shape[1])).copy()
        jac = np.zeros((self.n_units, y2.shape[1], x.shape[1]))
        if isinstance(self.jacobian_delta, str):
            check_choice(self.jacobian_delta, "jacobian_delta", ("auto",))
            sample = x[:: max(1, x.shape[0] // 2000)]
            nearest = nearest_units(w, sample, 1)[:, 0]
            schedules = replace(schedules, delta=0.25 * float(np.mean(np.sum((sample - w[nearest]) ** 2, axis=1))))
        self.jacobian_delta_ = schedules.delta
        rows = np.random.default_rng([self.seed_, 0]).integers(0, x.shape[0], self.n_steps)
        w, theta, jac = train_local_maps(w, theta, jac, x[rows], y2[rows], schedules, 0, self.engine, self.arch)
        w, theta, jac = (np.asarray(a, np.float64) for a in (w, theta, jac))
        if self.refine:
            theta, jac = refine_local_maps(w, theta, jac, x, y2, schedules.coop_range.final, self.refine_ridge)
        self.cluster_centers_, self.theta_, self.jacobian_ = w, theta, jac
        self._single_output = single
        self.t_ = self.n_steps
        return self

    def winners(self, X: np.ndarray) -> np.ndarray:
        """The unit whose Voronoi cell holds each row of X (nearest prototype; ties to the lower index)."""
        check_is_fitted(self)
        x = check_array(X, n_features=self.n_features_in_, dtype=np.float64)
        return nearest_units(self.cluster_centers_, x, 1)[:, 0]

    def predict(self, X: np.ndarray) -> np.ndarray:
        """theta_s + A_s (x - w_s) of each row's winner s, (n, M) (or (n,) after a 1-D y)."""
        check_is_fitted(self)
        x = check_array(X, n_features=self.n_features_in_, dtype=np.float64)
        s = nearest_units(self.cluster_centers_, x, 1)[:, 0]
        out = self.theta_[s] + np.einsum("nmd,nd->nm", self.jacobian_[s], x - self.cluster_centers_[s])
        return out[:, 0] if self._single_output else out
