"""What every online-trained model shares: the scikit-learn estimator face,
seeding, the block-seeded stimulus stream, chunked training and ``partial_fit``.

Stimuli are drawn in fixed blocks of ``BLOCK_STEPS`` steps, block k from its
own generator seeded by (random_state, 0, k), and initial weights from
(random_state, 1).  So the stimulus of step t does not depend on how the run
was chunked, checkpointed or resumed: an interrupted and resumed run sees
exactly the stimuli of an uninterrupted one.

As scikit-learn asks, ``__init__`` only stores the parameters; they are
checked, and the schedules built, when training starts (:meth:`fit`,
:meth:`initialize`, the first :meth:`partial_fit`), so ``set_params`` takes
effect at the next fit.  Learned state ends in ``_`` and exists only after
that (``t_``: online steps done, ``seed_``: the random seed used,
``n_features_in_``...).

Subclasses provide ``_validate_params()`` (check the parameters, build the
schedules), ``_setup(source)`` (allocate state and kernels),
``_initial_weights(source)``, ``_present(x, t0)`` (train on rows x as steps
t0, t0+1, ...) and ``quantization_error(X)``.  Data passed in is checked by
:func:`cortexsim.validation.check_array` (finite, non-empty, 2-D, and after
the first fit as wide as the data the model was fitted on).
"""

from __future__ import annotations

import warnings
from typing import Callable

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from ..errors import ConfigError
from ..features.base import ArraySource, StimulusSource
from ..kernels.geometry import normalise_periods
from ..validation import check_array, check_seed
from .persist import Persistent

BLOCK_STEPS = 4096

ProgressCallback = Callable[[int, int], None]


class OnlineModel(Persistent, BaseEstimator):
    """Base class: the online-training machinery (see the module docstring)."""

    def __sklearn_is_fitted__(self) -> bool:
        return "t_" in self.__dict__

    def _check_fitted(self) -> None:
        check_is_fitted(self)

    def _validate_params(self) -> None:
        """Check the parameters and build the schedules (subclasses)."""
        raise NotImplementedError

    def _resolve_seed(self) -> int:
        seed = check_seed(self.random_state)
        return int(np.random.SeedSequence().entropy % (2 ** 63)) if seed is None else seed

    def _training_source(self, X) -> StimulusSource:
        """A stimulus source as given, or an array checked and wrapped in an :class:`ArraySource`."""
        if isinstance(X, StimulusSource) and not isinstance(X, np.ndarray):
            return X
        return ArraySource(check_array(X), self.periods)

    def _check_X(self, X) -> np.ndarray:
        """Query data: a finite 2-D float32 array as wide as the data the model was fitted on."""
        self._check_fitted()
        return check_array(X, n_features=self.n_features_in_)

    def _resolve_input(self, source: StimulusSource) -> int:
        """Check the source's dimension against ``dim``; set ``n_features_in_`` and ``_periods``."""
        d = source.dim
        if self.dim is not None and self.dim != d:
            raise ConfigError("dim", f"is {self.dim} but the stimuli have {d} dimensions")
        periods = self.periods if self.periods is not None else getattr(source, "periods", None)
        try:
            self._periods = normalise_periods(periods, d)
        except ValueError as exc:
            raise ConfigError("periods", str(exc)) from None
        self.n_features_in_ = d
        return d

    def block_stimuli(self, source: StimulusSource, block: int) -> np.ndarray:
        """The stimuli of block ``block`` (BLOCK_STEPS rows): drawn from ``default_rng([seed_, 0, block])``,
        so chunking, checkpoints and resuming never change the stream."""
        rng = np.random.default_rng([self.seed_, 0, block])
        return check_array(source.sample(BLOCK_STEPS, rng), "stimuli", self.n_features_in_)

    # --------------------------------------------------------------- starting
    def _reset(self) -> None:
        """Forget everything learned, then check the parameters and build the schedules."""
        for key in [k for k in self.__dict__ if k.endswith("_") and not k.startswith("__")]:
            del self.__dict__[key]
        self.__dict__.pop("_host_arrays", None)
        self._validate_params()

    def _begin(self, source: StimulusSource) -> None:
        """Seed, allocate and initialise the weights: the state before step 0."""
        self.seed_ = self._resolve_seed()
        self._setup(source)
        self._w.from_numpy(self._initial_weights(source))
        self.t_ = 0

    def initialize(self, X: np.ndarray | StimulusSource | None = None) -> "OnlineModel":
        """Set the model up for training without training it: check the parameters,
        seed, allocate, and set the initial weights (from ``init``).  Then
        :meth:`train_steps` or :meth:`partial_fit` train it; :meth:`fit` does all.

        ``X``: a stimulus source or an (n_samples, D) array (its range places random
        initial weights); may be None when ``init`` is an array of weights.
        """
        self._reset()
        if X is None:
            if getattr(self, "init", None) is None or isinstance(self.init, str):
                raise ConfigError("X", "is needed to initialise, unless init is an array of initial weights")
            X = ArraySource(check_array(self._init_rows(), "init"), self.periods)
        self._begin(self._training_source(X))
        return self

    def _init_rows(self):
        """``init`` as the (N, D) rows of initial weights, or its name."""
        return self.init

    def _start(self, source: StimulusSource) -> "OnlineModel":
        """Deprecated: :meth:`initialize`."""
        warnings.warn("_start(source) is deprecated; use initialize(source)", DeprecationWarning, stacklevel=2)
        return self.initialize(source)

    def fit(self, X: np.ndarray | StimulusSource, y: None = None,
            progress: ProgressCallback | None = None) -> "OnlineModel":
        """Initialise and train for ``n_steps`` online steps of the model's rule (the SOM's:
        Schulten & Zeller eqs. [1], [7]-[10]) (returns self).

        ``X`` is a stimulus source (e.g. :class:`cortexsim.features.CorticalFeatures`)
        or an (n_samples, D) array whose rows are drawn at random, one per step;
        then ``labels_`` holds each row's winner.  ``y`` is ignored.
        ``progress(step, total)`` is called after each chunk.
        """
        self._reset()
        source = self._training_source(X)
        self._begin(source)
        self._train(source, progress)
        if isinstance(source, ArraySource):
            self.labels_ = self.predict(source.data)
        return self

    def _train(self, source: StimulusSource, progress: ProgressCallback | None) -> None:
        self.train_steps(source, self.n_steps, progress=progress)

    # --------------------------------------------------------------- training
    def train_steps(self, source: StimulusSource, n: int, progress: ProgressCallback | None = None,
                    should_stop: Callable[[], bool] | None = None) -> int:
        """Run up to ``n`` more online steps with stimuli from ``source`` (the
        block-seeded stream, so resumable).  Returns the step reached; stops
        early between chunks when ``should_stop()`` is true."""
        self._check_fitted()
        target = self.t_ + n
        while self.t_ < target:
            if should_stop is not None and should_stop():
                break
            t_end = min(target, self.t_ + self.chunk_size)
            first, last = self.t_ // BLOCK_STEPS, (t_end - 1) // BLOCK_STEPS
            x = np.concatenate([self.block_stimuli(source, b) for b in range(first, last + 1)])
            off = first * BLOCK_STEPS
            self._present(x[self.t_ - off:t_end - off], self.t_)
            self.t_ = t_end
            if progress is not None:
                progress(self.t_, target)
        return self.t_

    def partial_fit(self, X: np.ndarray, y: None = None) -> "OnlineModel":
        """Present the rows of ``X`` in order, one online step each, continuing
        the schedules from the current step (returns self).  The first call
        initialises (as :meth:`initialize` with ``X``); ``y`` is ignored."""
        if not self.__sklearn_is_fitted__():
            self._reset()
            x = check_array(X)
            self._begin(ArraySource(x, self.periods))
        else:
            x = check_array(X, n_features=self.n_features_in_)
        for t in range(0, x.shape[0], self.chunk_size):
            part = x[t:t + self.chunk_size]
            self._present(part, self.t_)
            self.t_ += part.shape[0]
        return self

    # ---------------------------------------------------------------- queries
    def score(self, X: np.ndarray, y: None = None) -> float:
        """Minus the quantization error: -mean ||v - w_s|| (higher is better; ``y`` is ignored)."""
        return -self.quantization_error(X)

    def get_state(self) -> dict:
        """Everything needed to continue training exactly where it stopped."""
        self._check_fitted()
        return {"weights": self._w.to_numpy(), "t": int(self.t_), "seed": int(self.seed_),
                "periods": np.asarray(self._periods, np.float64), "kind": self._kind}


def restore_setup(model: OnlineModel, w: np.ndarray, state: dict, source: StimulusSource | None) -> None:
    """The start of ``set_state``: on an unfitted model check the parameters and allocate for the
    (N, D) weights ``w`` and the state's periods (unless ``periods`` is set); set ``seed_``."""
    if source is not None and source.dim != w.shape[1]:
        raise ConfigError("weights", f"have {w.shape[1]} dimensions but the stimuli have {source.dim}")
    if not model.__sklearn_is_fitted__():
        model._reset()
        per = [float(p) or None for p in np.asarray(state.get("periods", np.zeros(w.shape[1])))]
        model._setup(ArraySource(w, per))
    model.seed_ = int(state["seed"])
