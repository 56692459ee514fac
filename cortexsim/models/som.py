"""The Kohonen self-organising map on a 2-D sheet (Schulten & Zeller eqs. [7]-[10]),
online or batch, on a rectangular or hexagonal lattice."""

from __future__ import annotations

from typing import Iterator, Sequence

import numpy as np

from ..errors import ConfigError
from ..features.base import ArraySource, StimulusSource
from ..kernels.bmu import find_bmus
from ..kernels.som import make_som_kernel
from ..kernels.som_batch import make_batch_som_kernel
from ..kernels.som_metrics import METRICS, find_bmus_metric, report
from ..kernels.som_missing import find_bmus_missing
from ..kernels.som_variants import NEIGHBORHOODS, make_som_variant_kernel
from ..validation import check_array, check_choice, check_int, check_number, check_optional_int, check_schedule
from .compat import renamed
from .lattice import LATTICES, check_lattice, unit_positions
from .missing import MISSING, MissingArraySource, check_array_missing, fill_missing
from .online import BLOCK_STEPS, ProgressCallback
from .sheet import INITS, SheetModel
from .som_inspect import QUERY_CHUNK, SOMInspection

ALGORITHMS = ("online", "batch")
SOM_INITS = INITS + ("samples", "pca")
INIT_SAMPLES = 4096  # samples drawn from a stimulus source to place "samples"/"pca" initial weights


class SOM(SOMInspection, SheetModel):
    """Kohonen map of an H x W sheet, trained online or in batch.

    Online (``algorithm="online"``): each step presents one stimulus v, finds
    the winner s = argmin_j d(v, w_j) (eq. [1]) and moves every unit by
    eq. [7], w_j += eps(t) h_js (v - w_j), with the neighbourhood h_js of
    the lattice distance (Gaussian: eq. [9]) and the exponential schedules of
    eqs. [8] and [10] over ``n_steps``.  Batch (``algorithm="batch"``,
    Kohonen's batch map): each of ``n_epochs`` epochs finds the winners of all
    samples against fixed weights, then sets every unit to the
    neighbourhood-weighted mean w_j = sum_i h_{j s_i} x_i / sum_i h_{j s_i};
    sigma then runs from sigma_i at the first epoch to sigma_f at the last
    (epsilon is not used).

    Parameters
    ----------
    shape : (H, W) of the sheet.
    dim : input dimension D (inferred from the data when None).
    topology : ``"torus"`` (periodic sheet) or ``"plane"`` (open edges).
    periods : per input dimension, its period or None; periodic dimensions use
        the shortest way round for distances and updates.  Taken from the
        stimulus source when None.
    sigma : neighbourhood width, a number (constant) or (sigma_i, sigma_f), in lattice units.
    epsilon : learning rate, a number or (eps_i, eps_f) (online only).
    n_steps : t_max, the number of online steps of :meth:`fit`.
    truncate : units farther than truncate*sigma from the winner are not updated
        (Gaussian: largest neglected h exp(-truncate^2/2), 3.4e-4 for the default 4).
    init : ``"random"`` (uniform over the data's range), ``"retinotopic"``,
        ``"samples"`` (random data rows), ``"pca"`` (a grid on the plane of the
        data's first two principal components, +-2 standard deviations, the first
        along the sheet's longer side), or the initial weights as an
        (H * W, D) or (H, W, D) array.
    random_state : seed (int) for the initial weights and the stimulus stream.
    arch : Taichi backend (``auto``, ``cpu``, ``cuda``, ``vulkan``, ``metal``).
    kernel_mode : ``auto``, ``serial``, ``parallel`` or ``dual`` (two CPU threads on one map, exact,
        default rule only; see cortexsim.kernels; online only).
    n_match : only the first n_match input dimensions choose the winner; the
        remaining ones are *outputs* attached to each unit (e.g. the motor
        vector V_j of Schulten & Zeller eq. [6]) that eq. [7] moves towards the presented
        values without their taking part in the match.  None: all dimensions (online only).
    lattice : ``"rectangular"`` or ``"hexagonal"`` (odd rows shifted by half a unit; six
        neighbours at distance 1; on a torus the height must be even).
    neighborhood : ``"gaussian"`` (eq. [9]), ``"bubble"``, ``"triangle"`` or ``"mexican_hat"``
        (:mod:`cortexsim.kernels.som_variants`).
    metric : input distance of the winner search: ``"euclidean"``, ``"manhattan"`` or
        ``"cosine"`` (no periodic dimensions).
    algorithm : ``"online"`` or ``"batch"`` (array data, no periodic dimensions, no n_match).
    n_epochs : epochs of batch training.
    missing : what a NaN in array data means.  ``"error"`` (default): refused, naming the
        row.  ``"ignore"``: a missing component (intrasom's and SOM Toolbox's rule): the
        winner is found on the sample's p present components of the n compared ones, the
        distance rescaled to all of them (Euclidean d^2 = (n/p) sum_present (v_k - w_jk)^2,
        Manhattan likewise; cosine over the present ones, unscaled), and training moves only
        the present components of the prototypes (batch: per component, the
        neighbourhood-weighted mean of the present values).  Queries (``predict``,
        ``transform``, ``quantization``, the errors, ``win_map``...) accept NaN the same way.
        A row with every compared component missing is refused.  NaN components are
        replaced by the column mean only to place ``"samples"``/``"pca"`` initial weights.
        Chunks of data without NaN run the ordinary kernels, so clean data gives the same
        weights under either setting (:mod:`cortexsim.kernels.som_missing`).

    The default choices (rectangular, Gaussian, Euclidean, online) use the
    factorised kernel of :mod:`cortexsim.kernels.som`; the others compile one
    kernel per choice.  Determinism: the same seed, parameters and backend give
    bit-identical weights (online, and batch, whose per-unit sums are gathered
    without float atomics); serial and parallel modes and different backends
    agree to float32 rounding.

    Attributes
    ----------
    weights_ : (H, W, D) float32, the prototypes w_j.
    labels_ : winner of each training row (after :meth:`fit` on an array).
    sigma_schedule_, epsilon_schedule_ : sigma(t) and eps(t) (eqs. [10], [8]).
    t_ : online steps done (batch: epochs done).  seed_ : the random seed used.  n_features_in_ : D.
    """

    _kind = "som"
    _inits = SOM_INITS
    _has_dual_mode = True

    def __init__(self, shape: Sequence[int] = (32, 32), dim: int | None = None,
                 topology: str = "torus", periods: Sequence[float | None] | None = None,
                 sigma: float | Sequence[float] = (8.0, 1.0),
                 epsilon: float | Sequence[float] = (0.5, 0.01), n_steps: int = 100_000,
                 truncate: float = 4.0, init: str | np.ndarray = "random", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536,
                 n_match: int | None = None, lattice: str = "rectangular", neighborhood: str = "gaussian",
                 metric: str = "euclidean", algorithm: str = "online", n_epochs: int = 10,
                 missing: str = "error"):
        super().__init__(shape=shape, dim=dim, topology=topology, periods=periods, n_steps=n_steps,
                         init=init, random_state=random_state, arch=arch, kernel_mode=kernel_mode,
                         chunk_size=chunk_size)
        self.sigma = sigma
        self.epsilon = epsilon
        self.truncate = truncate
        self.n_match = n_match
        self.lattice = lattice
        self.neighborhood = neighborhood
        self.metric = metric
        self.algorithm = algorithm
        self.n_epochs = n_epochs
        self.missing = missing

    _compiled_attrs = ("_kernel", "_missing_kernel")

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = self.missing == "ignore"
        return tags

    def _validate_params(self) -> None:
        super()._validate_params()
        check_optional_int(self.n_match, "n_match")
        check_number(self.truncate, "truncate", 0.0, low_open=True)
        check_choice(self.lattice, "lattice", LATTICES)
        check_lattice(self.lattice, self.shape, self.torus)
        check_choice(self.neighborhood, "neighborhood", NEIGHBORHOODS)
        check_choice(self.metric, "metric", METRICS)
        check_choice(self.algorithm, "algorithm", ALGORITHMS)
        check_int(self.n_epochs, "n_epochs", 1)
        check_choice(self.missing, "missing", MISSING)
        if self.algorithm == "batch" and self.n_match is not None:
            raise ConfigError("n_match", "is for online training; batch training matches all dimensions")
        # batch: sigma_i at epoch 0, sigma_f at the last epoch
        steps = max(self.n_epochs - 1, 1) if self.algorithm == "batch" else self.n_steps
        self.sigma_schedule_ = check_schedule(self.sigma, "sigma", steps)
        self.epsilon_schedule_ = check_schedule(self.epsilon, "epsilon", self.n_steps, high=1.0)

    sigma_schedule = renamed("sigma_schedule_", "sigma_schedule")
    epsilon_schedule = renamed("epsilon_schedule_", "epsilon_schedule")

    def _matched_dims(self) -> int:
        return self.n_features_in_ if self.n_match is None else self.n_match

    @property
    def _is_default_rule(self) -> bool:
        return (self.lattice, self.neighborhood, self.metric) == ("rectangular", "gaussian", "euclidean")

    def _build_kernel(self) -> None:
        if self.n_match is not None and self.n_match > self.n_features_in_:
            raise ConfigError("n_match", f"must be at most the input dimension {self.n_features_in_}, got {self.n_match}")
        periodic = any(p > 0 for p in self._periods)
        if self.metric == "cosine" and periodic:
            raise ConfigError("metric", "cosine distance has no meaning on periodic input dimensions; "
                                        "use euclidean or manhattan")
        h, w = self.shape
        if self._mode == "dual" and (self.algorithm == "batch" or not self._is_default_rule):
            raise ConfigError("kernel_mode", "'dual' (two CPU threads per map) exists for online training with "
                                             "the default rule (rectangular, gaussian, euclidean); "
                                             "use auto, serial or parallel")
        self._missing_kernel = None
        if self.algorithm == "batch":
            if periodic:
                raise ConfigError("algorithm", "batch training averages samples, which periodic input "
                                               "dimensions do not allow; use algorithm='online'")
            self._kernel = make_batch_som_kernel(h, w, self.n_features_in_, self._periods, self.torus,
                                                 self.lattice, self.neighborhood, self.metric, float(self.truncate))
            if self.missing == "ignore":
                self._missing_kernel = make_batch_som_kernel(
                    h, w, self.n_features_in_, self._periods, self.torus, self.lattice, self.neighborhood,
                    self.metric, float(self.truncate), missing=True)
            return
        if self.missing == "ignore":  # the general kernel, NaN-aware (compiled on first use)
            self._missing_kernel = make_som_variant_kernel(
                h, w, self.n_features_in_, self._periods, self.torus, self.lattice, self.neighborhood,
                self.metric, "serial" if self._mode == "dual" else self._mode, float(self.truncate),
                n_match=self.n_match, missing=True)
        if self._is_default_rule:
            self._kernel = make_som_kernel(h, w, self.n_features_in_, self._periods, self.torus, self._mode,
                                           float(self.truncate), n_match=self.n_match)
        else:
            self._kernel = make_som_variant_kernel(h, w, self.n_features_in_, self._periods, self.torus,
                                                   self.lattice, self.neighborhood, self.metric, self._mode,
                                                   float(self.truncate), n_match=self.n_match)

    # ------------------------------------------------------------ initialisation
    def _initial_weights(self, source: StimulusSource) -> np.ndarray:
        if not isinstance(self.init, str) or self.init not in ("samples", "pca"):
            return super()._initial_weights(source)
        rng = np.random.default_rng([self.seed_, 1])
        data = fill_missing(source.data) if isinstance(source, ArraySource) else \
            check_array(source.sample(INIT_SAMPLES, rng), "stimuli", self.n_features_in_)
        if self.init == "samples":
            rows = rng.choice(data.shape[0], self.n_units, replace=data.shape[0] < self.n_units)
            return np.ascontiguousarray(data[rows], np.float32)
        return self._pca_weights(np.asarray(data, np.float64))

    def _pca_weights(self, data: np.ndarray) -> np.ndarray:
        """Units on a grid in the plane of the first two principal components (+-2 s.d.)."""
        mean = data.mean(axis=0)
        cov = np.atleast_2d(np.cov(data - mean, rowvar=False))
        vals, vecs = np.linalg.eigh(cov)
        order = np.argsort(vals)[::-1]
        sd = np.sqrt(np.maximum(vals[order], 0.0))
        pc = vecs[:, order].T * sd[:, None]  # principal axes scaled by their standard deviation
        if pc.shape[0] < 2:
            pc = np.vstack([pc, np.zeros_like(pc)])
        pos = unit_positions(self.shape, self.lattice)
        span = np.ptp(pos, axis=0)
        coord = np.where(span > 0, 2 * (pos - pos.min(axis=0)) / np.where(span > 0, span, 1) - 1, 0.0)
        long_axis, short_axis = (0, 1) if self.shape[1] >= self.shape[0] else (1, 0)
        w = mean + 2 * (coord[:, long_axis, None] * pc[0] + coord[:, short_axis, None] * pc[1])
        return w.astype(np.float32)

    # ------------------------------------------------------------------ training
    def _check_rows(self, X, n_features: int | Sequence[int] | None = None) -> np.ndarray:
        """Array data: finite (``missing="error"``) or NaN where missing (``"ignore"``)."""
        if self.missing == "ignore":
            return check_array_missing(X, "X", n_features, self.n_match)
        try:
            return check_array(X, n_features=n_features)
        except ConfigError as exc:
            if "NaN" in exc.message and np.isnan(np.asarray(X, np.float64)).any():  # float64: no overflow warning
                raise ConfigError("X", f"{exc.message}; NaN is refused with missing='error' (the default), "
                                       f"missing='ignore' treats it as a missing value") from None
            raise

    def _training_source(self, X) -> StimulusSource:
        if isinstance(X, StimulusSource) and not isinstance(X, np.ndarray):
            return X
        x = self._check_rows(X)
        return MissingArraySource(x, self.periods) if self.missing == "ignore" else ArraySource(x, self.periods)

    def block_stimuli(self, source: StimulusSource, block: int) -> np.ndarray:
        """As :meth:`OnlineModel.block_stimuli` (the same stream); rows of data with missing
        values keep their NaN."""
        if not isinstance(source, MissingArraySource):
            return super().block_stimuli(source, block)
        rng = np.random.default_rng([self.seed_, 0, block])
        return check_array_missing(source.sample(BLOCK_STEPS, rng), "stimuli", self.n_features_in_, self.n_match)

    def _kernel_for(self, x: np.ndarray):
        """The NaN-aware kernel for data with NaN, else the ordinary one (clean data, same numbers)."""
        if self._missing_kernel is not None and np.isnan(x).any():
            return self._missing_kernel
        return self._kernel

    def fit(self, X: np.ndarray | StimulusSource, y: None = None,
            progress: ProgressCallback | None = None) -> "SOM":
        """Initialise and train: ``n_steps`` online steps, or ``n_epochs`` batch epochs (see the
        class docstring); ``labels_`` holds each training row's winner (array data)."""
        if self.algorithm == "online":
            return super().fit(X, y, progress)
        self._reset()
        source = self._training_source(X)
        self._begin(source)
        if not isinstance(source, ArraySource):
            raise ConfigError("X", "batch training needs an array of samples; use algorithm='online' "
                                   "for a stimulus source")
        # the winners against the final weights by the batch kernel's search: predict's numbers
        self.labels_ = self._train_batch(source.data, self.n_epochs, progress, labels=True).astype(np.int64)
        return self

    def _train_batch(self, x: np.ndarray, epochs: int, progress: ProgressCallback | None = None,
                     labels: bool = False) -> np.ndarray | None:
        import taichi as ti

        x = np.ascontiguousarray(x, np.float32)
        kernel = self._kernel_for(x)
        xd = ti.ndarray(ti.f32, shape=x.shape)
        xd.from_numpy(x)
        target = self.t_ + epochs
        while self.t_ < target:
            sg = float(self.sigma_schedule_.values(self.t_, self.t_ + 1)[0])
            self.last_winners_ = kernel.epoch(self._w, x, xd, sg)
            self.t_ += 1
            if progress is not None:
                progress(self.t_, target)
        return kernel.winners(self._w, xd) if labels else None

    def partial_fit(self, X: np.ndarray, y: None = None) -> "SOM":
        """Online: present the rows of ``X`` in order, one step each, continuing the schedules.
        Batch: one epoch over ``X``, continuing the sigma schedule.  The first call initialises."""
        if not self.__sklearn_is_fitted__():
            self._reset()
            x = self._check_rows(X)
            self._begin(MissingArraySource(x, self.periods) if self.missing == "ignore"
                        else ArraySource(x, self.periods))
        else:
            x = self._check_rows(X, n_features=self.n_features_in_)
        if self.algorithm == "batch":
            self._train_batch(x, 1)
            return self
        for t in range(0, x.shape[0], self.chunk_size):
            part = x[t:t + self.chunk_size]
            self._present(part, self.t_)
            self.t_ += part.shape[0]
        return self

    def _present(self, x: np.ndarray, t0: int) -> None:
        import taichi as ti

        if self.algorithm == "batch":
            raise ConfigError("algorithm", "online steps need algorithm='online'; batch trains by epochs")
        n = x.shape[0]
        sig = self.sigma_schedule_.values(t0, t0 + n)
        eps = self.epsilon_schedule_.values(t0, t0 + n)
        xs = ti.ndarray(ti.f32, shape=x.shape)
        xs.from_numpy(np.ascontiguousarray(x, np.float32))
        s_nd = ti.ndarray(ti.f32, shape=(n,))
        s_nd.from_numpy(sig)
        e_nd = ti.ndarray(ti.f32, shape=(n,))
        e_nd.from_numpy(eps)
        win = ti.ndarray(ti.i32, shape=(n,))
        self._kernel_for(x).train(self._w, xs, s_nd, e_nd, win, 0, n)
        self.last_winners_ = win.to_numpy()

    # ------------------------------------------------------------------- queries
    def _compared_chunks(self, X) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Winner search (eq. [1], the model's metric) on the matched dimensions, one chunk of
        QUERY_CHUNK rows of X at a time: (first, second, compared distance; squared if Euclidean).
        With ``missing="ignore"``, chunks holding NaN take the distance over the present components."""
        self._check_fitted()
        m = self._matched_dims()
        widths = sorted({m, self.n_features_in_})
        if not hasattr(X, "shape") or not hasattr(X, "__getitem__"):
            X = self._check_rows(X, n_features=widths)
        w = self._w.to_numpy()[:, :m]
        per = self._periods[:m]
        for i in range(0, max(len(X), 1), QUERY_CHUNK):
            x = self._check_rows(X[i:i + QUERY_CHUNK], n_features=widths)[:, :m]
            if self.missing == "ignore" and np.isnan(x).any():
                yield find_bmus_missing(w, x, per, self.metric)
            elif self.metric == "euclidean":
                yield find_bmus(w, x, per)
            else:
                yield find_bmus_metric(w, x, per, self.metric)

    def _bmu_chunks(self, X) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(first, second, distance d(v, w_first)) per chunk of rows of X."""
        for first, second, compared in self._compared_chunks(X):
            yield first, second, report(self.metric, compared)

    def _bmus(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(first, second, compared distance) of every row of X."""
        parts = list(self._compared_chunks(X))
        if len(parts) == 1:
            return parts[0]
        return tuple(np.concatenate(p) for p in zip(*parts))
