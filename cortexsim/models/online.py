"""What every online-trained model shares: seeding, the block-seeded stimulus
stream, chunked training and ``partial_fit``.

Stimuli are drawn in fixed blocks of ``BLOCK_STEPS`` steps, block k from its
own generator seeded by (random_state, 0, k), and initial weights from
(random_state, 1).  So the stimulus of step t does not depend on how the run
was chunked, checkpointed or resumed: an interrupted and resumed run sees
exactly the stimuli of an uninterrupted one.

Subclasses provide ``_setup(source)`` (allocate state and kernels),
``_initial_weights(source)``, ``_present(x, t0)`` (train on rows x as steps
t0, t0+1, ...) and ``_check_dim(x)``, and the attributes ``random_state``,
``periods``, ``dim`` and ``chunk_size``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import ConfigError
from ..features.base import ArraySource, StimulusSource, check_finite
from ..kernels.geometry import normalise_periods

BLOCK_STEPS = 4096

ProgressCallback = Callable[[int, int], None]


class OnlineModel:
    """Mixin: the online-training machinery (see the module docstring)."""

    _w = None
    t_: int = 0
    seed_: int | None = None

    def _resolve_seed(self) -> int:
        if self.random_state is None:
            return int(np.random.SeedSequence().entropy % (2 ** 63))
        if isinstance(self.random_state, (int, np.integer)) and self.random_state >= 0:
            return int(self.random_state)
        raise ConfigError("random_state", f"must be None or an integer >= 0, got {self.random_state!r}")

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

    def _block_stimuli(self, source: StimulusSource, block: int) -> np.ndarray:
        rng = np.random.default_rng([self.seed_, 0, block])
        return check_finite(np.asarray(source.sample(BLOCK_STEPS, rng), dtype=np.float32), "stimuli")

    def _start(self, source: StimulusSource) -> None:
        """Seed, allocate and initialise the weights: the state before step 0."""
        self.seed_ = self._resolve_seed()
        self.t_ = 0
        self._setup(source)
        self._w.from_numpy(self._initial_weights(source))

    def get_state(self) -> dict:
        """Everything needed to continue training exactly where it stopped."""
        self._check_fitted()
        return {"weights": self._w.to_numpy(), "t": int(self.t_), "seed": int(self.seed_),
                "periods": np.asarray(self._periods, np.float64), "kind": self._kind}

    def _check_fitted(self) -> None:
        if self._w is None:
            raise RuntimeError(f"this {type(self).__name__} is not fitted yet; call fit() first")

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
            x = np.concatenate([self._block_stimuli(source, b) for b in range(first, last + 1)])
            off = first * BLOCK_STEPS
            self._present(x[self.t_ - off:t_end - off], self.t_)
            self.t_ = t_end
            if progress is not None:
                progress(self.t_, target)
        return self.t_

    def partial_fit(self, X, y=None):
        """Present the rows of ``X`` in order, one online step each, continuing
        the schedules from the current step.  Initialises on the first call."""
        x = check_finite(np.atleast_2d(np.asarray(X, dtype=np.float32)))
        if self._w is None:
            self._start(ArraySource(x, self.periods))
        self._check_dim(x)
        for t in range(0, x.shape[0], self.chunk_size):
            part = x[t:t + self.chunk_size]
            self._present(part, self.t_)
            self.t_ += part.shape[0]
        return self
