"""The Lorenz flow and the Henon map: chaotic series for tests of predictors."""

from __future__ import annotations

import numpy as np

from ..validation import check_int, check_number, check_seed


def lorenz(n: int, *, sample_every: float = 0.05, step: float = 0.01, sigma: float = 10.0,
           rho: float = 28.0, beta: float = 8.0 / 3.0, discard: float = 20.0,
           seed: int | None = None) -> np.ndarray:
    """``n`` samples (n, 3) of the Lorenz (1963) flow, RK4 with step h:

        dx/dt = sigma (y - x),  dy/dt = x (rho - z) - y,  dz/dt = x y - beta z.

    Starts at (1, 1, 1) (``seed`` given: plus a normal offset of scale 1), one sample every
    ``sample_every`` time units after ``discard`` time units of transient.
    """
    check_int(n, "n", 1)
    h = check_number(step, "step", 0.0, low_open=True)
    every = check_number(sample_every, "sample_every", h)
    check_number(discard, "discard", 0.0)
    seed = check_seed(seed, "seed")
    state = np.ones(3) + (0.0 if seed is None else np.random.default_rng([seed]).normal(size=3))

    def rate(s: np.ndarray) -> np.ndarray:
        return np.array([sigma * (s[1] - s[0]), s[0] * (rho - s[2]) - s[1], s[0] * s[1] - beta * s[2]])

    per_sample = max(1, int(round(every / h)))
    skip = int(round(discard / (per_sample * h)))
    out = np.empty((n, 3))
    for i in range(skip + n):
        for _ in range(per_sample):
            k1 = rate(state)
            k2 = rate(state + 0.5 * h * k1)
            k3 = rate(state + 0.5 * h * k2)
            k4 = rate(state + h * k3)
            state = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i >= skip:
            out[i - skip] = state
    return out


def henon(n: int, *, a: float = 1.4, b: float = 0.3, discard: int = 100,
          seed: int | None = None) -> np.ndarray:
    """``n`` iterates (n, 2) of the Henon (1976) map x' = 1 - a x^2 + y, y' = b x.

    Starts at (0, 0) (``seed`` given: uniform in [-0.1, 0.1)^2, inside the basin), after
    ``discard`` iterates of transient.
    """
    check_int(n, "n", 1)
    check_int(discard, "discard", 0)
    seed = check_seed(seed, "seed")
    x, y = (0.0, 0.0) if seed is None else tuple(np.random.default_rng([seed]).uniform(-0.1, 0.1, 2))
    out = np.empty((n, 2))
    for i in range(discard + n):
        x, y = 1.0 - a * x * x + y, b * x
        if i >= discard:
            out[i - discard] = (x, y)
    return out
