"""What the SOM and the elastic net share: a 2-D sheet of prototypes trained
online (seeding and the resumable stimulus stream come from
:mod:`cortexsim.models.online`)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..backend import ensure_init
from ..errors import ConfigError
from ..features.base import ArraySource, StimulusSource, as_source, check_finite
from ..kernels.bmu import find_bmus
from ..kernels.modes import resolve_mode
from .online import OnlineModel, ProgressCallback

TOPOLOGIES = ("torus", "plane")
INITS = ("random", "retinotopic")



def _check_shape(shape: Any) -> tuple[int, int]:
    try:
        h, w = (int(s) for s in shape)
    except (TypeError, ValueError):
        raise ConfigError("shape", f"must be (height, width), got {shape!r}") from None
    if h < 1 or w < 1 or (h, w) != tuple(shape):
        raise ConfigError("shape", f"must be two integers >= 1, got {shape!r}")
    return h, w


class SheetModel(OnlineModel):
    """Base class; see :class:`cortexsim.SOM` and :class:`cortexsim.ElasticNet`."""

    _kind = "sheet"

    def __init__(self, shape: Sequence[int] = (32, 32), dim: int | None = None,
                 topology: str = "torus", periods: Sequence[float | None] | None = None,
                 n_steps: int = 100_000, init: str = "random", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536):
        self.shape = _check_shape(shape)
        if topology not in TOPOLOGIES:
            raise ConfigError("topology", f"must be one of {', '.join(TOPOLOGIES)}, got {topology!r}")
        if not (isinstance(n_steps, int) and n_steps >= 1):
            raise ConfigError("n_steps", f"must be an integer >= 1, got {n_steps!r}")
        if init not in INITS:
            raise ConfigError("init", f"must be one of {', '.join(INITS)}, got {init!r}")
        if dim is not None and (not isinstance(dim, int) or dim < 1):
            raise ConfigError("dim", f"must be an integer >= 1, got {dim!r}")
        if not (isinstance(chunk_size, int) and chunk_size >= 1):
            raise ConfigError("chunk_size", f"must be an integer >= 1, got {chunk_size!r}")
        self.dim = dim
        self.topology = topology
        self.periods = None if periods is None else tuple(periods)
        self.n_steps = n_steps
        self.init = init
        self.random_state = random_state
        self.arch = arch
        self.kernel_mode = kernel_mode
        self.chunk_size = chunk_size
        self._w = None          # Taichi ndarray (N, D) of the weights
        self.t_ = 0             # online steps done
        self.seed_: int | None = None

    # ------------------------------------------------------------------ setup
    @property
    def n_units(self) -> int:
        return self.shape[0] * self.shape[1]

    @property
    def torus(self) -> bool:
        return self.topology == "torus"

    def _setup(self, source: StimulusSource) -> None:
        import taichi as ti

        ensure_init(self.arch)
        d = self._resolve_input(source)
        self._mode = resolve_mode(self.kernel_mode, self.n_units)
        self._w = ti.ndarray(ti.f32, shape=(self.n_units, d))
        self._build_kernel()

    def _initial_weights(self, source: StimulusSource) -> np.ndarray:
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

    # --------------------------------------------------------------- training
    def fit(self, X, y=None, progress: ProgressCallback | None = None):
        """Initialise the weights and train for ``n_steps`` online steps.

        ``X`` is a stimulus source (e.g. :class:`cortexsim.features.CorticalFeatures`)
        or an (n_samples, D) array whose rows are drawn at random, one per step.
        """
        source = as_source(X, self.periods)
        self._start(source)
        self.train_steps(source, self.n_steps, progress=progress)
        return self

    def _present(self, x: np.ndarray, t0: int) -> None:
        """Train on the stimuli ``x`` as steps t0, t0+1, ... (subclasses)."""
        raise NotImplementedError

    def _build_kernel(self) -> None:
        raise NotImplementedError

    # ---------------------------------------------------------------- queries
    def _check_dim(self, x: np.ndarray) -> None:
        if x.ndim != 2 or x.shape[1] != self.n_features_in_:
            raise ConfigError("X", f"must have shape (n, {self.n_features_in_}), got {x.shape}")

    @property
    def weights(self) -> np.ndarray:
        """The prototypes as an (H, W, D) float32 array (a copy)."""
        self._check_fitted()
        return self._w.to_numpy().reshape(self.shape[0], self.shape[1], -1)

    @weights.setter
    def weights(self, value: np.ndarray) -> None:
        self._check_fitted()
        v = np.asarray(value, np.float32).reshape(self.n_units, -1)
        if v.shape[1] != self.n_features_in_:
            raise ConfigError("weights", f"must have {self.n_features_in_} features, got {v.shape[1]}")
        self._w.from_numpy(check_finite(v, "weights"))

    @property
    def n_match_(self) -> int:
        """How many leading dimensions choose the winner (all, unless a subclass says otherwise)."""
        return self.n_features_in_

    def _bmus(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Winner search on the matched dimensions; X may hold just those or all D."""
        self._check_fitted()
        x = check_finite(np.atleast_2d(np.asarray(X, dtype=np.float32)))
        m = self.n_match_
        if x.ndim != 2 or x.shape[1] not in (m, self.n_features_in_):
            want = f"{m} or {self.n_features_in_}" if m != self.n_features_in_ else f"{m}"
            raise ConfigError("X", f"must have shape (n, {want}), got {x.shape}")
        return find_bmus(self._w.to_numpy()[:, :m], x[:, :m], self._periods[:m])

    def predict(self, X) -> np.ndarray:
        """Index (row-major) of the winning unit for each sample."""
        return self._bmus(X)[0].astype(np.int64)

    def transform(self, X) -> np.ndarray:
        """Winner coordinates (row, column) on the sheet for each sample, shape (n, 2)."""
        idx = self.predict(X)
        return np.stack(np.divmod(idx, self.shape[1]), axis=1)

    def quantization_error(self, X) -> float:
        """Mean distance ||v - w_s|| between each sample and its winner."""
        return float(np.mean(np.sqrt(self._bmus(X)[2])))

    def topographic_error(self, X) -> float:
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
        """Restore :meth:`get_state`'s output (``source`` gives D when not fitted)."""
        w = np.asarray(state["weights"], np.float32)
        if w.shape[0] != self.n_units:
            raise ConfigError("weights", f"has {w.shape[0]} units; this sheet has {self.n_units}")
        self.seed_ = int(state["seed"])
        per = [float(p) or None for p in np.asarray(state["periods"])]
        if self._w is None:
            src = source if source is not None else ArraySource(w, per)
            if self.periods is None:
                self.periods = tuple(per)
            self._setup(src)
        self._w.from_numpy(w)
        self.t_ = int(state["t"])

    def __repr__(self) -> str:
        return f"{type(self).__name__}(shape={self.shape}, topology={self.topology!r}, n_steps={self.n_steps})"
