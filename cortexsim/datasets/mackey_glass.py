"""The Mackey-Glass delay equation, integrated by RK4 with Hermite delay interpolation.

    dx/dt = a x(t - tau) / (1 + x(t - tau)^10) - b x(t),   a = 0.2, b = 0.1

(Mackey & Glass 1977; with tau = 17 the chaotic attractor of dimension ~2.1 on
which Martinetz, Berkovich & Schulten 1993 trained the neural gas).

The classical fourth-order Runge-Kutta step needs x(t - tau) at t, t + h/2
and t + h.  With tau a whole number m of steps, the ends are grid values, and
the midpoint x(t - tau + h/2) is the cubic Hermite interpolant of the two grid
values and their derivatives (which the step stored), itself accurate to
O(h^4), so the scheme keeps fourth order (a linear interpolant would cost it:
O(h^2)).  ``tests/test_datasets.py`` checks the order against a 10x finer step.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..validation import check_int, check_number, check_seed


def _rate(x: float, x_delayed: float, a: float, b: float, power: float) -> float:
    return a * x_delayed / (1.0 + x_delayed ** power) - b * x


def mackey_glass(n: int, tau: float = 17.0, *, sample_every: float = 1.0, step: float = 0.1,
                 x0: float = 1.2, discard: float = 500.0, a: float = 0.2, b: float = 0.1,
                 power: float = 10.0, seed: int | None = None) -> np.ndarray:
    """``n`` samples of the Mackey-Glass series, one every ``sample_every`` time units (float64).

    The history x(t <= 0) is the constant ``x0`` (``seed`` given: x0 times a random factor
    in [0.9, 1.1), so that seeds give different trajectories on the same attractor); the
    first ``discard`` time units (the transient) are dropped.  ``step`` h must divide both
    ``tau`` and ``sample_every`` into whole numbers of steps.
    """
    check_int(n, "n", 1)
    tau = check_number(tau, "tau", 0.0, low_open=True)
    h = check_number(step, "step", 0.0, low_open=True)
    every = check_number(sample_every, "sample_every", 0.0, low_open=True)
    discard = check_number(discard, "discard", 0.0)
    x0 = check_number(x0, "x0", 0.0, low_open=True)
    seed = check_seed(seed, "seed")
    m = int(round(tau / h))
    per_sample = int(round(every / h))
    if abs(m * h - tau) > 1e-9 * tau or m < 1:
        raise ConfigError("step", f"must divide tau = {tau:g} into whole steps, got {h:g}")
    if abs(per_sample * h - every) > 1e-9 * every or per_sample < 1:
        raise ConfigError("step", f"must divide sample_every = {every:g} into whole steps, got {h:g}")
    if seed is not None:
        x0 *= float(np.random.default_rng([seed]).uniform(0.9, 1.1))
    skip = int(round(discard / every))
    n_steps = (skip + n - 1) * per_sample
    # Ring buffers of the last m + 1 grid values and their derivatives: index j % (m + 1)
    # holds step j; before t = 0 the history is constant (derivative 0).
    size = m + 1
    xs = np.full(size, x0)
    fs = np.zeros(size)
    x = x0
    fs[0] = _rate(x, x0, a, b, power)
    out = np.empty(n)
    if skip == 0:
        out[0] = x
    half = 0.5 * h
    for j in range(n_steps):
        lag0 = (j - m) % size          # step j - m: x(t - tau)
        lag1 = (j - m + 1) % size      # step j - m + 1: x(t + h - tau)
        xa, xb = xs[lag0], xs[lag1]
        # on [-tau, 0] the delayed x is the constant history: slope 0 at both ends
        fa, fb = (fs[lag0], fs[lag1]) if j >= m else (0.0, 0.0)
        # cubic Hermite at the midpoint: (xa + xb)/2 + h (fa - fb)/8
        xmid = 0.5 * (xa + xb) + h * (fa - fb) / 8.0
        k1 = _rate(x, xa, a, b, power)
        k2 = _rate(x + half * k1, xmid, a, b, power)
        k3 = _rate(x + half * k2, xmid, a, b, power)
        k4 = _rate(x + h * k3, xb, a, b, power)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        slot = (j + 1) % size
        xs[slot] = x
        fs[slot] = _rate(x, xb, a, b, power)
        if (j + 1) % per_sample == 0:
            i = (j + 1) // per_sample - skip
            if i >= 0:
                out[i] = x
    return out
