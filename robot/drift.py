"""Long-term drift of the muscles' gains (seed Fig. 7 bottom).

Wear, temperature and creep of the rubber slowly change how much force each
rubbertuator makes at a given pressure, so the pressure-to-position relation
drifts over hours.  Each muscle's relative gain ``g`` follows an
Ornstein-Uhlenbeck process (a random walk pulled weakly back to 1 so that it
stays bounded over a long run), updated exactly at intervals ``dt``:

    g <- 1 + (g - 1) a + s sqrt(1 - a^2) xi,   a = exp(-dt / T),  xi ~ N(0, 1),

with stationary standard deviation ``s`` and correlation time ``T``.  For
``t << T`` this is a random walk with ``std(g(t) - 1) = s sqrt(2 t / T)``.
"""

from __future__ import annotations

import math

import numpy as np


class GainDrift:
    def __init__(self, n_muscles: int, stationary_std: float, time_constant: float,
                 update_period: float, enabled: bool = True):
        self.n = n_muscles
        self.std = stationary_std
        self.time_constant = time_constant
        self.update_period = update_period
        self.enabled = enabled
        self.gains = np.ones(n_muscles)
        self._next_update = update_period
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        """Fresh muscles (all gains 1), random stream from ``rng``."""
        self.gains = np.ones(self.n)
        self._next_update = self.update_period
        self._rng = rng

    def advance(self, time: float) -> bool:
        """Apply every update due up to simulated ``time``; True if the gains changed."""
        if not self.enabled or time < self._next_update:
            return False
        a = math.exp(-self.update_period / self.time_constant)
        kick = self.std * math.sqrt(1.0 - a * a)
        while time >= self._next_update:
            self.gains = 1.0 + (self.gains - 1.0) * a + kick * self._rng.standard_normal(self.n)
            self._next_update += self.update_period
        return True
