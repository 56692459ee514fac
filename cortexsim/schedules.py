"""Learning-parameter schedules.

Schulten & Zeller's eqs. [8] and [10] anneal the learning rate and the neighbourhood
width exponentially between an initial and a final value:

    eps(t)   = eps_i   * (eps_f   / eps_i)  ** (t / t_max)               [8]
    sigma(t) = sigma_i * (sigma_f / sigma_i) ** (t / t_max)              [10]

A constant schedule (initial == final) is allowed: the phase-transition
sweeps run at fixed sigma.  Past t_max the final value is held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .errors import ConfigError


@dataclass(frozen=True)
class ExponentialSchedule:
    """Exponential interpolation initial -> final over ``n_steps`` (eqs. [8], [10])."""

    initial: float
    final: float
    n_steps: int

    def __post_init__(self) -> None:
        for name, v in (("initial", self.initial), ("final", self.final)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(name, f"schedule values must be finite and > 0, got {v!r}")
        if self.n_steps < 1:
            raise ConfigError("n_steps", f"must be >= 1, got {self.n_steps!r}")

    @classmethod
    def from_value(cls, value: float | Sequence[float], n_steps: int, name: str) -> "ExponentialSchedule":
        """Build from a number (constant) or an ``(initial, final)`` pair, naming ``name`` in errors."""
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            pair = (float(value), float(value))
        else:
            try:
                pair = tuple(float(v) for v in value)  # type: ignore[union-attr]
            except (TypeError, ValueError):
                raise ConfigError(name, f"must be a number or an (initial, final) pair, got {value!r}") from None
            if len(pair) != 2:
                raise ConfigError(name, f"must be a number or an (initial, final) pair, got {value!r}")
        for v in pair:
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(name, f"values must be finite and > 0, got {value!r}")
        return cls(pair[0], pair[1], int(n_steps))

    def values(self, t0: int, t1: int) -> np.ndarray:
        """The schedule at steps t0 <= t < t1, as float32."""
        t = np.arange(t0, t1, dtype=np.float64)
        frac = np.minimum(t / self.n_steps, 1.0)
        return (self.initial * (self.final / self.initial) ** frac).astype(np.float32)

    def __call__(self, t: int) -> float:
        return float(self.values(t, t + 1)[0])
