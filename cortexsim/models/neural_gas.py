"""Neural gas vector quantisation (Martinetz, Berkovich & Schulten 1993)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..backend import ensure_init
from ..errors import ConfigError
from ..features.base import ArraySource, StimulusSource, as_source, check_finite
from ..kernels.bmu import find_bmus
from ..kernels.modes import resolve_mode
from ..kernels.neural_gas import (batch_neural_gas_epoch, make_neural_gas_kernel, max_ranks,
                                  ranks_needed)
from ..schedules import ExponentialSchedule
from .online import OnlineModel, ProgressCallback  # seeding, block-seeded stream, partial_fit

INITS = ("uniform", "samples")
ALGORITHMS = ("online", "batch")



def _positive_int(value: Any, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ConfigError(name, f"must be an integer >= {minimum}, got {value!r}")
    return int(value)


class NeuralGas(OnlineModel):
    """N prototypes w_i distributed over data of any dimension by neural gas.

    Each online step ranks the units by their distance to the stimulus v
    (k_i = 0 for the nearest) and moves all of them,

        w_i <- w_i + eps(t) exp(-k_i / lambda(t)) (v - w_i),

    with eps and lambda annealed exponentially (the form of the seed's eqs.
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
    init : ``"uniform"`` over the data's bounding box, or ``"samples"`` (N stimuli).
    algorithm : ``"online"`` or ``"batch"`` (Cottrell et al. 2006; array data
        only, ``n_epochs`` epochs with lambda annealed over them).
    random_state, arch, kernel_mode, chunk_size : as :class:`cortexsim.SOM`.
    """

    _kind = "neural_gas"
    _chl = False

    def __init__(self, n_units: int = 100, dim: int | None = None,
                 periods: Sequence[float | None] | None = None,
                 lam: float | Sequence[float] = (10.0, 0.01),
                 epsilon: float | Sequence[float] = (0.5, 0.005), n_steps: int = 40_000,
                 tol: float = 1e-4, init: str = "uniform", algorithm: str = "online",
                 n_epochs: int = 30, random_state: int | None = None, arch: str | None = None,
                 kernel_mode: str = "auto", chunk_size: int = 65_536):
        self.n_units = _positive_int(n_units, "n_units")
        self.n_steps = _positive_int(n_steps, "n_steps")
        self.n_epochs = _positive_int(n_epochs, "n_epochs")
        self.chunk_size = _positive_int(chunk_size, "chunk_size")
        if dim is not None:
            dim = _positive_int(dim, "dim")
        if init not in INITS:
            raise ConfigError("init", f"must be one of {', '.join(INITS)}, got {init!r}")
        if algorithm not in ALGORITHMS:
            raise ConfigError("algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
        if not (isinstance(tol, (int, float)) and 0 < tol < 1):
            raise ConfigError("tol", f"must be a number in (0, 1), got {tol!r}")
        self.dim = dim
        self.periods = None if periods is None else tuple(periods)
        self.lam = lam
        self.epsilon = epsilon
        self.tol = float(tol)
        self.init = init
        self.algorithm = algorithm
        self.random_state = random_state
        self.arch = arch
        self.kernel_mode = kernel_mode
        self.lam_schedule = ExponentialSchedule.from_value(lam, n_steps, "lam")
        self.epsilon_schedule = ExponentialSchedule.from_value(epsilon, n_steps, "epsilon")
        if self.epsilon_schedule.initial > 1 or self.epsilon_schedule.final > 1:
            raise ConfigError("epsilon", f"learning rates must be in (0, 1], got {epsilon!r}")
        self._w = None      # Taichi ndarray (N, D)
        self.t_ = 0
        self.seed_: int | None = None

    # ------------------------------------------------------------------ setup
    def _setup(self, source: StimulusSource) -> None:
        import taichi as ti

        ensure_init(self.arch)
        d = self._resolve_input(source)
        self._mode = resolve_mode(self.kernel_mode, self.n_units)
        lam_max = max(self.lam_schedule.initial, self.lam_schedule.final)
        self._k_max = max_ranks(lam_max, self.tol, self.n_units)
        self._w = ti.ndarray(ti.f32, shape=(self.n_units, d))
        self._kernel = make_neural_gas_kernel(self.n_units, d, self._periods, self._mode,
                                              self._k_max, self._chl)
        self._setup_graph()

    def _setup_graph(self) -> None:
        """Allocate the edge state (subclasses with CHL)."""

    def _initial_weights(self, source: StimulusSource) -> np.ndarray:
        rng = np.random.default_rng([self.seed_, 1])
        if self.init == "samples":
            return check_finite(np.asarray(source.sample(self.n_units, rng), np.float32), "stimuli")
        lo, hi = (np.asarray(b, np.float64) for b in source.bounds())
        return rng.uniform(lo, hi, size=(self.n_units, lo.shape[0])).astype(np.float32)

    # --------------------------------------------------------------- training
    def fit(self, X, y=None, progress: ProgressCallback | None = None):
        """Initialise and train: ``n_steps`` online steps, or ``n_epochs`` batch epochs.

        ``X`` is a stimulus source or an (n_samples, D) array (rows drawn at
        random, one per online step; all rows per batch epoch).
        """
        source = as_source(X, self.periods)
        self._start(source)
        if self.algorithm == "batch":
            self._fit_batch(source, progress)
        else:
            self.train_steps(source, self.n_steps, progress=progress)
        return self

    def _fit_batch(self, source: StimulusSource, progress: ProgressCallback | None) -> None:
        if not isinstance(source, ArraySource):
            raise ConfigError("algorithm", "batch neural gas needs an array of data, not a stimulus source")
        if any(self._periods):
            raise ConfigError("algorithm", "batch neural gas does not support periodic dimensions")
        lam = ExponentialSchedule(self.lam_schedule.initial, self.lam_schedule.final,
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
        lam = self.lam_schedule.values(t0, t0 + n)
        pf = np.empty((n, 3), np.float32)
        pf[:, 0] = 1.0 / lam
        pf[:, 1] = self.epsilon_schedule.values(t0, t0 + n)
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
        self._kernel.train(self._w, xs, pf_nd, pi_nd, getattr(self, "_age", None), 0, n)
        out = pi_nd.to_numpy()
        self.last_winners_ = out[:, 1]
        self.last_second_winners_ = out[:, 2]

    # ---------------------------------------------------------------- queries
    def _check_dim(self, x: np.ndarray) -> None:
        if x.ndim != 2 or x.shape[1] != self.n_features_in_:
            raise ConfigError("X", f"must have shape (n, {self.n_features_in_}), got {x.shape}")

    @property
    def cluster_centers_(self) -> np.ndarray:
        """The prototypes w_i as an (N, D) float32 array (a copy)."""
        self._check_fitted()
        return self._w.to_numpy()

    @cluster_centers_.setter
    def cluster_centers_(self, value: np.ndarray) -> None:
        self._check_fitted()
        v = check_finite(np.asarray(value, np.float32), "cluster_centers_")
        if v.shape != (self.n_units, self.n_features_in_):
            raise ConfigError("cluster_centers_", f"must have shape {(self.n_units, self.n_features_in_)}, got {v.shape}")
        self._w.from_numpy(np.ascontiguousarray(v))

    def _bmus(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self._check_fitted()
        x = check_finite(np.atleast_2d(np.asarray(X, dtype=np.float32)))
        self._check_dim(x)
        return find_bmus(self._w.to_numpy(), x, self._periods)

    def predict(self, X) -> np.ndarray:
        """Index of the nearest unit (the Voronoi cell) for each sample."""
        return self._bmus(X)[0].astype(np.int64)

    def quantization_error(self, X) -> float:
        """Mean distance ||v - w_s|| between each sample and its nearest unit."""
        return float(np.mean(np.sqrt(self._bmus(X)[2])))

    def distortion(self, X) -> float:
        """Mean squared distance ||v - w_s||^2 (the quantity neural gas minimises as lambda -> 0)."""
        return float(np.mean(self._bmus(X)[2].astype(np.float64)))

    # ------------------------------------------------------------ persistence
    def set_state(self, state: dict[str, Any], source: StimulusSource | None = None) -> None:
        """Restore :meth:`get_state`'s output (``source`` gives D when not fitted)."""
        w = np.asarray(state["weights"], np.float32)
        if w.ndim != 2 or w.shape[0] != self.n_units:
            raise ConfigError("weights", f"must have {self.n_units} rows, got shape {w.shape}")
        self.seed_ = int(state["seed"])
        per = [float(p) or None for p in np.asarray(state["periods"])]
        if self._w is None:
            if self.periods is None:
                self.periods = tuple(per)
            self._setup(source if source is not None else ArraySource(w, per))
        self._w.from_numpy(w)
        self.t_ = int(state["t"])

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_units={self.n_units}, n_steps={self.n_steps})"

