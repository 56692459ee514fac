"""The stimulus-source protocol and the source that wraps an array."""

from __future__ import annotations

from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from ..errors import ConfigError


@runtime_checkable
class StimulusSource(Protocol):
    """Anything that draws training vectors.

    ``dim``: the dimension D; ``periods``: per dimension the period or None;
    ``sample(n, rng)`` returns an (n, D) float32 array; ``bounds()`` returns
    the per-dimension (low, high) arrays that initialise weights.
    """

    dim: int
    periods: tuple[float | None, ...] | None

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray: ...

    def bounds(self) -> tuple[np.ndarray, np.ndarray]: ...


def check_finite(x: np.ndarray, name: str = "X") -> np.ndarray:
    """Refuse NaN/inf input with a message naming the first bad row."""
    bad = ~np.isfinite(x)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise ConfigError(name, f"contains NaN or infinite values (first at row {row})")
    return x


class ArraySource:
    """Draws rows of a fixed data set uniformly at random (with replacement)."""

    def __init__(self, data: np.ndarray, periods: Sequence[float | None] | None = None):
        x = np.asarray(data, dtype=np.float32)
        if x.ndim != 2 or x.shape[0] == 0:
            raise ConfigError("X", f"must be a non-empty 2-D array (n_samples, n_features), got shape {x.shape}")
        self.data = check_finite(x)
        self.dim = x.shape[1]
        self.periods = None if periods is None else tuple(periods)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.data[rng.integers(0, self.data.shape[0], size=n)]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.data.min(axis=0), self.data.max(axis=0)
        if self.periods is not None:
            for k, p in enumerate(self.periods):
                if p:
                    lo[k], hi[k] = 0.0, p
        return lo, hi


def as_source(X, periods=None) -> StimulusSource:
    """A :class:`StimulusSource` for a source or an array-like."""
    if isinstance(X, StimulusSource) and not isinstance(X, np.ndarray):
        return X
    return ArraySource(np.asarray(X), periods)
