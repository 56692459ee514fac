"""Neural gas vector quantisation (Martinetz, Berkovich & Schulten 1993)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from sklearn.base import ClusterMixin

from ..backend import current_arch, ensure_init
from ..errors import ConfigError
from ..features.base import ArraySource, StimulusSource
from ..kernels.bmu import find_bmus
from ..kernels.modes import MODES, resolve_mode
from ..kernels.neural_gas import (batch_neural_gas_epoch, make_neural_gas_kernel, max_ranks,
                                  ranks_needed)
from ..memory import check_map_memory
from ..schedules import ExponentialSchedule
from ..validation import (check_arch, check_array, check_choice, check_init, check_int, check_number,
                          check_optional_int, check_periods, check_schedule, check_seed)
from .compat import renamed
from .online import OnlineModel, ProgressCallback, restore_setup  # seeding, block-seeded stream, partial_fit
from .persist import track_device_state

INITS = ("uniform", "samples")
ALGORITHMS = ("online", "batch")


class NeuralGas(ClusterMixin, OnlineModel):
    """N prototypes w_i distributed over data of any dimension by neural gas.

    Each online step ranks the units by their distance to the stimulus v
    (k_i = 0 for the nearest) and moves all of them,

        w_i <- w_i + eps(t) exp(-k_i / lambda(t)) (v - w_i),

    with eps and lambda annealed exponentially (the form of Schulten & Zeller's eqs.
    [8], [10]).  Only the K(t) nearest units are ranked; the others' factor
    exp(-k/lambda) is below ``tol`` (see :mod:`cortexsim.kernels.neural_gas`).

    Parameters
    ----------
    n_units : N.
    dim : input dimension D (from the data when None).
    periods : per input dimension its period or None (shortest way round).
    lam : rank decay lambda, a number or (lambda_i, lambda_f); default 10 -> 0.01.
    epsilon : learning rate, a number or (eps_i, eps_f) in (0, 1]; default 0.5 -> 0.005
        (Martinetz et al. 1993).
    n_steps : t_max, the online steps of :meth:`fit`.
    tol : rank cut-off; units whose update factor is below ``tol`` times the
        winner's are skipped.
    init : ``"uniform"`` over the data's bounding box, ``"samples"`` (N stimuli), or the
        initial prototypes as an (N, D) array.
    algorithm : ``"online"`` or ``"batch"`` (Cottrell et al. 2006; array data
        only, ``n_epochs`` epochs with lambda annealed over them).
    random_state, arch, kernel_mode, chunk_size : as :class:`cortexsim.SOM`.

    Attributes
    ----------
    cluster_centers_ : (N, D) float32, the prototypes w_i.
    labels_ : nearest unit of each training row (after :meth:`fit` on an array).
    lam_schedule_, epsilon_schedule_ : lambda(t) and eps(t).
    t_ : online steps (batch: epochs) done.  seed_ : the random seed used.  n_features_in_ : D.
    """

    _kind = "neural_gas"
    _chl = False
    _device_attrs = ("_w",)
    _compiled_attrs = ("_kernel",)

    def __init__(self, n_units: int = 100, dim: int | None = None,
                 periods: Sequence[float | None] | None = None,
                 lam: float | Sequence[float] = (10.0, 0.01),
                 epsilon: float | Sequence[float] = (0.5, 0.005), n_steps: int = 40_000,
                 tol: float = 1e-4, init: str | np.ndarray = "uniform", algorithm: str = "online",
                 n_epochs: int = 30, random_state: int | None = None, arch: str | None = None,
                 kernel_mode: str = "auto", chunk_size: int = 65_536):
        self.n_units = n_units
        self.dim = dim
        self.periods = periods
        self.lam = lam
        self.epsilon = epsilon
        self.n_steps = n_steps
        self.tol = tol
        self.init = init
        self.algorithm = algorithm
        self.n_epochs = n_epochs
        self.random_state = random_state
        self.arch = arch
        self.kernel_mode = kernel_mode
        self.chunk_size = chunk_size

    # ------------------------------------------------------------------ setup
    def _validate_params(self) -> None:
        check_int(self.n_units, "n_units", 1)
        check_int(self.n_steps, "n_steps", 1)
        check_int(self.n_epochs, "n_epochs", 1)
        check_int(self.chunk_size, "chunk_size", 1)
        check_optional_int(self.dim, "dim")
        check_init(self.init, INITS, self.n_units)
        check_choice(self.algorithm, "algorithm", ALGORITHMS)
        check_number(self.tol, "tol", 0.0, 1.0, low_open=True, high_open=True)
        check_periods(self.periods)
        check_seed(self.random_state)
        check_arch(self.arch)
        check_choice(self.kernel_mode, "kernel_mode", MODES)
        self.lam_schedule_ = check_schedule(self.lam, "lam", self.n_steps)
        self.epsilon_schedule_ = check_schedule(self.epsilon, "epsilon", self.n_steps, high=1.0)

    lam_schedule = renamed("lam_schedule_", "lam_schedule")
    epsilon_schedule = renamed("epsilon_schedule_", "epsilon_schedule")

    def _setup(self, source: StimulusSource) -> None:
        ensure_init(self.arch)
        d = self._resolve_input(source)
        # the TRN's edge storage counts too: adjacency slots, or the dense (N, N) int32 ages
        dense = self._chl and getattr(self, "edge_storage", "adjacency") == "dense"
        check_map_memory("n_units", f"{self.n_units} units", self.n_units, d, current_arch(),
                         n_edges_matrix=self.n_units if dense else 0,
                         n_graph_units=self.n_units if self._chl and not dense else 0)
        self._allocate()

    def _allocate(self) -> None:
        import taichi as ti

        # kernel_mode_: the mode "auto" chose; "dual" (two threads, exact) for the neural gas without CHL
        self._mode = self.kernel_mode_ = resolve_mode(self.kernel_mode, self.n_units, dual=not self._chl)
        lam_max = max(self.lam_schedule_.initial, self.lam_schedule_.final)
        self._k_max = max_ranks(lam_max, self.tol, self.n_units)
        self._w = ti.ndarray(ti.f32, shape=(self.n_units, self.n_features_in_))
        self._kernel = make_neural_gas_kernel(self.n_units, self.n_features_in_, self._periods, self._mode,
                                              self._k_max, self._chl)
        self._setup_graph()
        track_device_state(self)

    def _setup_graph(self) -> None:
        """Allocate the edge state (subclasses with CHL)."""

    def _initial_weights(self, source: StimulusSource) -> np.ndarray:
        if not isinstance(self.init, str):
            return check_init(self.init, INITS, self.n_units, self.n_features_in_)
        rng = np.random.default_rng([self.seed_, 1])
        if self.init == "samples":
            return check_array(source.sample(self.n_units, rng), "stimuli", self.n_features_in_)
        lo, hi = (np.asarray(b, np.float64) for b in source.bounds())
        return rng.uniform(lo, hi, size=(self.n_units, lo.shape[0])).astype(np.float32)

    # --------------------------------------------------------------- training
    def _train(self, source: StimulusSource, progress: ProgressCallback | None) -> None:
        """``n_steps`` online steps, or ``n_epochs`` batch epochs (array data: all rows per epoch)."""
        if self.algorithm == "batch":
            self._fit_batch(source, progress)
        else:
            self.train_steps(source, self.n_steps, progress=progress)

    def _fit_batch(self, source: StimulusSource, progress: ProgressCallback | None) -> None:
        if not isinstance(source, ArraySource):
            raise ConfigError("algorithm", "batch neural gas needs an array of data, not a stimulus source")
        if any(self._periods):
            raise ConfigError("algorithm", "batch neural gas does not support periodic dimensions")
        lam = ExponentialSchedule(self.lam_schedule_.initial, self.lam_schedule_.final,
                                  max(self.n_epochs - 1, 1)).values(0, self.n_epochs)
        w = self._w.to_numpy()
        for e, lam_e in enumerate(lam):
            w = batch_neural_gas_epoch(w, source.data, float(lam_e), self.tol)
            if progress is not None:
                progress(e + 1, self.n_epochs)
        self._w.from_numpy(w)
        self.t_ = self.n_epochs

    def _step_arrays(self, t0: int, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's per-step arrays pf = (1/lambda, eps, T) and pi = (K, -, -)."""
        lam = self.lam_schedule_.values(t0, t0 + n)
        pf = np.empty((n, 3), np.float32)
        pf[:, 0] = 1.0 / lam
        pf[:, 1] = self.epsilon_schedule_.values(t0, t0 + n)
        pf[:, 2] = self._lifetimes(t0, n)
        pi = np.zeros((n, 3), np.int32)
        pi[:, 0] = np.minimum(ranks_needed(lam, self.tol, self.n_units), self._k_max)
        return pf, pi

    def _lifetimes(self, t0: int, n: int) -> np.ndarray:
        return np.zeros(n, np.float32)

    def _present(self, x: np.ndarray, t0: int) -> None:
        import taichi as ti

        n = x.shape[0]
        pf, pi = self._step_arrays(t0, n)
        xs = ti.ndarray(ti.f32, shape=x.shape)
        xs.from_numpy(np.ascontiguousarray(x, np.float32))
        pf_nd = ti.ndarray(ti.f32, shape=pf.shape)
        pf_nd.from_numpy(pf)
        pi_nd = ti.ndarray(ti.i32, shape=pi.shape)
        pi_nd.from_numpy(pi)
        self._kernel.train(self._w, xs, pf_nd, pi_nd, getattr(self, "_graph", None), 0, n)
        out = pi_nd.to_numpy()
        self.last_winners_ = out[:, 1]
        self.last_second_winners_ = out[:, 2]

    # ---------------------------------------------------------------- queries
    @property
    def cluster_centers_(self) -> np.ndarray:
        """The prototypes w_i as an (N, D) float32 array (a copy)."""
        self._check_fitted()
        return self._w.to_numpy()

    @cluster_centers_.setter
    def cluster_centers_(self, value: np.ndarray) -> None:
        self._check_fitted()
        v = check_array(value, "cluster_centers_", self.n_features_in_)
        if v.shape[0] != self.n_units:
            raise ConfigError("cluster_centers_", f"must have shape {(self.n_units, self.n_features_in_)}, got {v.shape}")
        self._w.from_numpy(np.ascontiguousarray(v))

    def _bmus(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = self._check_X(X)
        return find_bmus(self._w.to_numpy(), x, self._periods)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Index of the nearest unit, s = argmin_i ||v - w_i|| (its Voronoi cell; Schulten & Zeller
        eq. [1]), for each sample."""
        return self._bmus(X)[0].astype(np.int64)

    def quantization_error(self, X: np.ndarray) -> float:
        """Mean distance ||v - w_s|| between each sample and its nearest unit."""
        return float(np.mean(np.sqrt(self._bmus(X)[2])))

    def distortion(self, X: np.ndarray) -> float:
        """Mean squared distance ||v - w_s||^2 (the quantity neural gas minimises as lambda -> 0)."""
        return float(np.mean(self._bmus(X)[2].astype(np.float64)))

    # ------------------------------------------------------------ persistence
    def set_state(self, state: dict[str, Any], source: StimulusSource | None = None) -> None:
        """Restore :meth:`get_state`'s output (``source``, if given, must have the weights' D)."""
        w = np.asarray(state["weights"], np.float32)
        if w.ndim != 2 or w.shape[0] != self.n_units:
            raise ConfigError("weights", f"must have {self.n_units} rows, got shape {w.shape}")
        restore_setup(self, w, state, source)
        self._w.from_numpy(w)
        self.t_ = int(state["t"])
