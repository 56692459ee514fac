"""Long-term drift of the muscles' gains (Schulten & Zeller Fig. 7 bottom).

Wear, temperature and creep of the rubber slowly change how much force each
rubbertuator makes at a given pressure, so the pressure-to-position relation
drifts over hours.  Two components, both multiplying each muscle's gain:

**Wander** (on by default).  Each muscle's relative gain ``g`` follows an
Ornstein-Uhlenbeck process (a random walk pulled weakly back to 1 so that it
stays bounded over a long run), updated exactly at intervals ``dt``:

    g <- 1 + (g - 1) a + s sqrt(1 - a^2) xi,   a = exp(-dt / T),  xi ~ N(0, 1),

with stationary standard deviation ``s`` and correlation time ``T``.  For
``t << T`` this is a random walk with ``std(g(t) - 1) = s sqrt(2 t / T)``.

**Ageing** (off by default: ``aging_rate = 0``).  Rubber fatigues and its
braid loosens with use, so a rubbertuator slowly and monotonically loses force
over hours of operation, each muscle at its own speed.  Muscle ``i`` ages at
the rate ``r_i = aging_rate max(0, 1 + aging_spread xi_i)`` (relative gain lost
per hour of simulated time, drawn once per reset), and

    g_i(t) = g_OU,i(t) max(AGING_FLOOR, 1 - r_i t / 3600 s).

Because agonist and antagonist age differently, the difference of their
forces, and with it every joint's equilibrium at a given pressure command,
moves steadily in one direction: unlike the wander, this error grows without
bound for a map that stops learning.  Its parameters come from the controller
preset (``[arm] aging_rate``, ``aging_spread``; :mod:`cortexsim.robot.controllers.settings`)
or a SoftArm preset dict's ``drift`` section.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

SECONDS_PER_HOUR = 3600.0
#: An aged muscle keeps at least this fraction of its gain (the law stays physical).
AGING_FLOOR = 0.2


class GainDrift:
    """Per-muscle gain multipliers: a bounded OU wander times an optional monotone ageing.

    Parameters
    ----------
    n_muscles : number of muscles (gains).
    stationary_std, time_constant : ``s`` and ``T`` (s) of the OU wander.
    update_period : ``dt`` (s), the simulated time between gain updates.
    enabled : False keeps every gain at 1.
    aging_rate : mean relative gain lost per hour of simulated time (0: no ageing).
    aging_spread : relative spread of the muscles' ageing rates (std of ``xi_i``'s factor).
    """

    def __init__(self, n_muscles: int, stationary_std: float, time_constant: float,
                 update_period: float, enabled: bool = True, aging_rate: float = 0.0,
                 aging_spread: float = 0.5):
        self.n = n_muscles
        self.std = stationary_std
        self.time_constant = time_constant
        self.update_period = update_period
        self.enabled = enabled
        self.aging_rate = float(aging_rate)
        self.aging_spread = float(aging_spread)
        self.gains = np.ones(n_muscles)
        self.wander = np.ones(n_muscles)
        self.rates = np.zeros(n_muscles)  # per-muscle ageing rates (1/h)
        self._next_update = update_period
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator, aging_rng: np.random.Generator | None = None) -> None:
        """Fresh muscles (all gains 1), random wander from ``rng``.

        The ageing rates are drawn from ``aging_rng`` (a separate stream, so that
        switching ageing on does not change the wander; None: a fixed stream); none
        is drawn when the ageing is off.
        """
        self.gains = np.ones(self.n)
        self.wander = np.ones(self.n)
        self._next_update = self.update_period
        self._rng = rng
        self.rates = np.zeros(self.n)
        if self.aging_rate > 0:
            source = aging_rng if aging_rng is not None else np.random.default_rng(0)
            self.rates = self.aging_rate * np.maximum(0.0, 1.0 + self.aging_spread * source.standard_normal(self.n))

    def aging_factor(self, time: float) -> np.ndarray:
        """The ageing multiplier of each muscle at simulated ``time`` (s)."""
        return np.maximum(AGING_FLOOR, 1.0 - self.rates * (time / SECONDS_PER_HOUR))

    def advance(self, time: float) -> bool:
        """Apply every update due up to simulated ``time``; True if the gains changed."""
        if not self.enabled or time < self._next_update:
            return False
        a = math.exp(-self.update_period / self.time_constant)
        kick = self.std * math.sqrt(1.0 - a * a)
        while time >= self._next_update:
            self.wander = 1.0 + (self.wander - 1.0) * a + kick * self._rng.standard_normal(self.n)
            self._next_update += self.update_period
        aged = self.aging_factor(self._next_update - self.update_period) if self.aging_rate > 0 else 1.0
        self.gains = self.wander * aged
        return True

    # ---------------------------------------------------------- persistence
    def get_state(self) -> dict[str, Any]:
        """Everything that continues this drift exactly: gains, schedule, random stream."""
        return {"gains": self.gains.tolist(), "wander": self.wander.tolist(), "rates": self.rates.tolist(),
                "next_update": float(self._next_update), "rng": self._rng.bit_generator.state}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state` (the random stream continues where it was)."""
        self.gains = np.asarray(state["gains"], np.float64).copy()
        self.wander = np.asarray(state["wander"], np.float64).copy()
        self.rates = np.asarray(state["rates"], np.float64).copy()
        self._next_update = float(state["next_update"])
        rng = np.random.default_rng()
        rng.bit_generator.state = state["rng"]
        self._rng = rng
