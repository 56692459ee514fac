"""What the SOM and the elastic net share: a 2-D sheet of prototypes trained
online (the estimator face, seeding and the resumable stimulus stream come
from :mod:`cortexsim.models.online`)."""

from __future__ import annotations

import warnings
from typing import Any, Sequence

import numpy as np
from sklearn.base import ClusterMixin, TransformerMixin

from ..backend import current_arch, ensure_init
from ..errors import ConfigError
from ..features.base import StimulusSource
from ..kernels.bmu import find_bmus
from ..kernels.modes import MODES, resolve_mode
from ..memory import check_map_memory
from ..validation import (check_arch, check_array, check_choice, check_init, check_int, check_optional_int,
                          check_periods, check_seed, check_shape)
from .compat import renamed
from .persist import track_device_state
from .online import OnlineModel, restore_setup

TOPOLOGIES = ("torus", "plane")
INITS = ("random", "retinotopic")


class SheetModel(ClusterMixin, TransformerMixin, OnlineModel):
    """Base class; see :class:`cortexsim.SOM` and :class:`cortexsim.ElasticNet`.

    Learned attributes: ``weights_`` (H, W, D), ``labels_`` (winner of each
    training row, array data only), ``n_features_in_``, ``t_``, ``seed_``,
    ``last_winners_`` (of the last chunk presented).
    """

    _kind = "sheet"
    _inits: tuple[str, ...] = INITS  # the named initialisations (the SOM adds some)
    _device_attrs = ("_w",)
    _compiled_attrs = ("_kernel",)
    _has_dual_mode = False  # kernel_mode="dual" (two CPU threads per map): the SOM says True

    def __init__(self, shape: Sequence[int] = (32, 32), dim: int | None = None,
                 topology: str = "torus", periods: Sequence[float | None] | None = None,
                 n_steps: int = 100_000, init: str | np.ndarray = "random", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536):
        self.shape = shape
        self.dim = dim
        self.topology = topology
        self.periods = periods
        self.n_steps = n_steps
        self.init = init
        self.random_state = random_state
        self.arch = arch
        self.kernel_mode = kernel_mode
        self.chunk_size = chunk_size

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.transformer_tags.preserves_dtype = []  # transform gives integer sheet coordinates
        return tags

    # ------------------------------------------------------------------ setup
    @property
    def n_units(self) -> int:
        """H * W."""
        h, w = check_shape(self.shape)
        return h * w

    @property
    def torus(self) -> bool:
        return self.topology == "torus"

    def _validate_params(self) -> None:
        check_shape(self.shape)
        check_choice(self.topology, "topology", TOPOLOGIES)
        check_int(self.n_steps, "n_steps", 1)
        check_init(self._init_rows(), self._inits, self.n_units)
        check_optional_int(self.dim, "dim")
        check_int(self.chunk_size, "chunk_size", 1)
        check_periods(self.periods)
        check_seed(self.random_state)
        check_arch(self.arch)
        check_choice(self.kernel_mode, "kernel_mode", MODES)

    def _init_rows(self):
        """``init`` with an (H, W, D) array of weights read as (H * W, D)."""
        if isinstance(self.init, str) or np.ndim(self.init) != 3:
            return self.init
        return np.reshape(self.init, (-1, np.shape(self.init)[-1]))

    def _setup(self, source: StimulusSource) -> None:
        ensure_init(self.arch)
        d = self._resolve_input(source)
        check_map_memory("shape", f"{self.shape[0]} x {self.shape[1]} units", self.n_units, d, current_arch())
        self._allocate()

    def _allocate(self) -> None:
        import taichi as ti

        self._mode = resolve_mode(self.kernel_mode, self.n_units, dual=self._has_dual_mode)
        self._w = ti.ndarray(ti.f32, shape=(self.n_units, self.n_features_in_))
        self._build_kernel()
        track_device_state(self)

    def _initial_weights(self, source: StimulusSource) -> np.ndarray:
        if not isinstance(self.init, str):
            return check_init(self._init_rows(), self._inits, self.n_units, self.n_features_in_)
        rng = np.random.default_rng([self.seed_, 1])
        lo, hi = (np.asarray(b, np.float64) for b in source.bounds())
        d = lo.shape[0]
        w = rng.uniform(lo, hi, size=(self.n_units, d))
        if self.init == "retinotopic" and d >= 2:
            # x, y follow the sheet coordinates (a coarse initial retinotopy, as in
            # Obermayer et al. 1992); the other features start near the middle of their range.
            h, wd = self.shape
            yy, xx = np.mgrid[0:h, 0:wd]
            w[:, 0] = lo[0] + (xx.ravel() + 0.5) / wd * (hi[0] - lo[0])
            w[:, 1] = lo[1] + (yy.ravel() + 0.5) / h * (hi[1] - lo[1])
            mid = (lo[2:] + hi[2:]) / 2
            w[:, 2:] = mid + 0.02 * (w[:, 2:] - mid)
        return w.astype(np.float32)

    def _present(self, x: np.ndarray, t0: int) -> None:
        """Train on the stimuli ``x`` as steps t0, t0+1, ... (subclasses)."""
        raise NotImplementedError

    def _build_kernel(self) -> None:
        raise NotImplementedError

    # ---------------------------------------------------------------- queries
    @property
    def weights_(self) -> np.ndarray:
        """The prototypes w_j as an (H, W, D) float32 array (a copy); assigning one sets them."""
        self._check_fitted()
        return self._w.to_numpy().reshape(self.shape[0], self.shape[1], -1)

    @weights_.setter
    def weights_(self, value: np.ndarray) -> None:
        self._check_fitted()
        v = np.asarray(value)
        if v.size != self.n_units * self.n_features_in_:
            raise ConfigError("weights", f"must hold {self.shape[0]} x {self.shape[1]} x {self.n_features_in_} "
                                         f"numbers, got shape {v.shape}")
        self._w.from_numpy(check_array(v.reshape(self.n_units, -1), "weights", self.n_features_in_))

    weights = renamed("weights_", "weights")

    @property
    def n_match_(self) -> int:
        """Deprecated: the number of matched dimensions is the parameter ``n_match`` (None: all D)."""
        warnings.warn("n_match_ is deprecated and will be removed in the next release; the matched "
                      "dimensions are the parameter n_match (None: all)", DeprecationWarning, stacklevel=2)
        return self._matched_dims()

    def _matched_dims(self) -> int:
        """How many leading dimensions choose the winner (all, unless a subclass says otherwise)."""
        return self.n_features_in_

    def _bmus(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Winner search (Schulten & Zeller eq. [1]) on the matched dimensions; X may hold just those or all D."""
        self._check_fitted()
        m = self._matched_dims()
        x = check_array(X, n_features=sorted({m, self.n_features_in_}))
        return find_bmus(self._w.to_numpy()[:, :m], x[:, :m], self._periods[:m])

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Index (row-major) of the winning unit s = argmin_j ||v - w_j|| (eq. [1]) for each sample."""
        return self._bmus(X)[0].astype(np.int64)

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Winner coordinates (row, column) on the sheet for each sample, shape (n, 2)."""
        idx = self.predict(X)
        return np.stack(np.divmod(idx, self.shape[1]), axis=1)

    def quantization_error(self, X: np.ndarray) -> float:
        """Mean distance ||v - w_s|| between each sample and its winner."""
        return float(np.mean(np.sqrt(self._bmus(X)[2])))

    def topographic_error(self, X: np.ndarray) -> float:
        """Fraction of samples whose first and second winners are not adjacent
        on the sheet (8-neighbourhood; wrapping on a torus) (Kiviluoto 1996)."""
        first, second, _ = self._bmus(X)
        h, w = self.shape
        dy = np.abs(first // w - second // w)
        dx = np.abs(first % w - second % w)
        if self.torus:
            dy = np.minimum(dy, h - dy)
            dx = np.minimum(dx, w - dx)
        return float(np.mean(np.maximum(dx, dy) > 1))

    # ------------------------------------------------------------ persistence
    def set_state(self, state: dict[str, Any], source: StimulusSource | None = None) -> None:
        """Restore :meth:`get_state`'s output (``source``, if given, must have the weights' D)."""
        w = np.asarray(state["weights"], np.float32)
        if w.ndim != 2 or w.shape[0] != self.n_units:
            raise ConfigError("weights", f"has shape {w.shape}; this sheet has {self.n_units} units")
        restore_setup(self, w, state, source)
        self._w.from_numpy(w)
        self.t_ = int(state["t"])
