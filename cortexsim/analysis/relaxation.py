"""Relaxation of the flat sheet below threshold: the linearised rate of one lattice mode,
its measured amplitude, and the fitted relaxation time (docs/phase_transition.md,
"Critical slowing-down").

The averaged Kohonen dynamics (Schulten & Zeller eqs. [1], [7], [9]; Ritter & Schulten
1988) of the columnar component z of a flat L_y x L_x sheet, linearised about z = 0 on
the *lattice* (stimuli (x, y) uniform, density 1 per lattice cell; one stimulus per
step; z-input of variance zeta), is, per step,

    <dz(r)> = (eps / N) sum_s h(r - s) [ -z(r) - zeta (Lap z)(s) ],

with N = L_x L_y units, h the truncated Gaussian the kernel uses and Lap the 5-point
lattice Laplacian (the winner cells' areas change by -v3 (Lap z)(s), to first order).
A mode z = a cos(k.r) therefore relaxes with rate (per step)

    lambda(k) = (eps / N) (zeta K2(k) h_hat(k) - H0),
    K2(k) = 4 sin^2(k_x/2) + 4 sin^2(k_y/2),
    h_hat(k) = sum_{d in D} exp(-|d|^2 / 2 sigma_h^2) cos(k.d),   H0 = h_hat(0),

D the offsets the kernel updates (|d| <= truncate sigma_h, each torus unit once), and
relaxation time tau = -1 / lambda below threshold.  The continuum limit gives back
K2 -> k^2, h_hat -> 2 pi sigma_h^2 exp(-sigma_h^2 k^2 / 2).

Everything is numpy on plain arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def kernel_offsets(sigma_h: float, truncate: float, shape: tuple[int, int]) -> np.ndarray:
    """(n, 2) offsets (d_row, d_col) the serial SOM kernel updates around a winner on an
    (H, W) torus: the disc d_row^2 + d_col^2 <= (truncate sigma_h)^2, the window clipped to
    -(size // 2) .. size - size // 2 - 1 when it would wrap onto itself (kernels/som.py)."""
    r = int(math.floor(truncate * sigma_h))
    cut2 = (truncate * sigma_h) ** 2
    out = []
    lo_hi = []
    for size in shape:
        lo, hi = (-(size // 2), -(size // 2) + size) if 2 * r + 1 >= size else (-r, r + 1)
        lo_hi.append((lo, hi))
    (ylo, yhi), (xlo, xhi) = lo_hi
    for dy in range(ylo, yhi):
        rem = cut2 - dy * dy
        if rem < 0:
            continue
        m = int(math.floor(math.sqrt(rem)))
        for dx in range(max(xlo, -m), min(xhi, m + 1)):
            out.append((dy, dx))
    return np.asarray(out, dtype=np.int64)


def kernel_transform(k: np.ndarray, sigma_h: float, truncate: float, shape: tuple[int, int]) -> np.ndarray:
    """h_hat(k) = sum_{d in D} exp(-|d|^2 / 2 sigma_h^2) cos(k.d) for wavevectors ``k``
    (..., 2) = (k_row, k_col); h_hat(0) = H0, the lattice sum of the truncated Gaussian."""
    d = kernel_offsets(sigma_h, truncate, shape).astype(np.float64)
    h = np.exp(-np.sum(d ** 2, axis=1) / (2 * sigma_h ** 2))
    kd = np.tensordot(np.asarray(k, np.float64), d.T, axes=([-1], [0]))
    return np.sum(h * np.cos(kd), axis=-1)


def laplacian_symbol(k: np.ndarray) -> np.ndarray:
    """K2(k) = 4 sin^2(k_row/2) + 4 sin^2(k_col/2): minus the 5-point lattice Laplacian's
    eigenvalue for e^{i k.r} (k^2 in the continuum)."""
    k = np.asarray(k, np.float64)
    return np.sum(4 * np.sin(k / 2) ** 2, axis=-1)


def mode_wavevector(n: tuple[int, int], shape: tuple[int, int]) -> np.ndarray:
    """k = 2 pi (n_row / H, n_col / W) of the torus mode with integer index n."""
    return 2 * np.pi * np.array([n[0] / shape[0], n[1] / shape[1]], np.float64)


def nearest_mode(k_target: float, shape: tuple[int, int]) -> tuple[int, int]:
    """The allowed torus mode n = (n_row, n_col), n_row >= n_col >= 0, whose |k| is nearest
    ``k_target`` (ties: the smaller n_row)."""
    best, best_d = (0, 0), math.inf
    for a in range(0, shape[0] // 2 + 1):
        for b in range(0, min(a, shape[1] // 2) + 1):
            d = abs(float(np.linalg.norm(mode_wavevector((a, b), shape))) - k_target)
            if d < best_d - 1e-12:
                best, best_d = (a, b), d
    return best


def relaxation_rate(n: tuple[int, int], zeta: float, sigma_h: float, epsilon: float,
                    shape: tuple[int, int], truncate: float = 4.0) -> float:
    """lambda = (eps / N)(zeta K2(k) h_hat(k) - H0) per step for mode n (module docstring);
    negative (decay) below the mode's threshold zeta_k = H0 / (K2 h_hat)."""
    k = mode_wavevector(n, shape)
    n_units = shape[0] * shape[1]
    h0 = float(kernel_transform(np.zeros(2), sigma_h, truncate, shape))
    hk = float(kernel_transform(k, sigma_h, truncate, shape))
    return epsilon / n_units * (zeta * float(laplacian_symbol(k)) * hk - h0)


def relaxation_time(n: tuple[int, int], zeta: float, sigma_h: float, epsilon: float,
                    shape: tuple[int, int], truncate: float = 4.0) -> float:
    """tau = -1 / lambda (steps) below threshold; inf at or above the mode's threshold."""
    lam = relaxation_rate(n, zeta, sigma_h, epsilon, shape, truncate)
    return -1.0 / lam if lam < 0 else math.inf


def mode_threshold_variance(n: tuple[int, int], sigma_h: float, shape: tuple[int, int],
                            truncate: float = 4.0) -> float:
    """zeta_k = H0 / (K2(k) h_hat(k)): the z-variance at which mode n stops decaying."""
    k = mode_wavevector(n, shape)
    return float(kernel_transform(np.zeros(2), sigma_h, truncate, shape)
                 / (laplacian_symbol(k) * kernel_transform(k, sigma_h, truncate, shape)))


def mode_phase(n: tuple[int, int], shape: tuple[int, int]) -> np.ndarray:
    """k.r on the (H, W) sheet, r = (row + 1/2, col + 1/2) the units' retinal positions."""
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float64)
    k = mode_wavevector(n, shape)
    return k[0] * (rows + 0.5) + k[1] * (cols + 0.5)


def mode_projection(z: np.ndarray, n: tuple[int, int]) -> float:
    """a = (2 / N) sum_r z(r) cos(k.r): the amplitude of a cos(k.r) in ``z`` (exact for a
    single mode; linear, so its average over seeds averages the noise out)."""
    z = np.asarray(z, np.float64)
    return float(2.0 * np.sum(z * np.cos(mode_phase(n, z.shape))) / z.size)


@dataclass(frozen=True)
class RelaxationFit:
    """Fitted decay a(t) = a0 exp(-t / tau) of the seed-mean amplitude: ``tau``, ``tau_err``
    (jackknife standard error over seeds), ``t_max`` (end of the fit window, steps) and
    ``n_seeds``."""

    tau: float
    tau_err: float
    t_max: float
    n_seeds: int


def fit_decay_time(t: np.ndarray, a: np.ndarray, a0: float) -> float:
    """tau minimising sum (a - a0 e^{-t/tau})^2 (a0 fixed: the imposed amplitude; bounded
    scalar minimisation over log tau)."""
    from scipy.optimize import minimize_scalar

    t, a = np.asarray(t, np.float64), np.asarray(a, np.float64)
    span = max(float(t[-1]), 1.0)

    def loss(log_tau: float) -> float:
        return float(np.sum((a - a0 * np.exp(-t / math.exp(log_tau))) ** 2))
    res = minimize_scalar(loss, bounds=(math.log(span / 100), math.log(span * 100)), method="bounded")
    return math.exp(res.x)


def fit_relaxation(t: np.ndarray, a: np.ndarray, a0: float, floor: float = math.exp(-1.5)) -> RelaxationFit:
    """Fit a0 exp(-t / tau) to the mean over seeds (rows of ``a``, seeds x samples) on the
    window where that mean is still above ``floor`` a0 (chosen from the data: it decays
    through ~1.5 tau there, well above its noise); the error bar is the jackknife over
    seeds, sqrt((n - 1)/n sum (tau_(i) - tau_(.))^2), each tau_(i) fitted without seed i
    on the same window.  The mean is linear in each run, so averaging removes the
    eps-noise without biasing the decay (a per-seed log fit would be biased)."""
    t = np.asarray(t, np.float64)
    a = np.atleast_2d(np.asarray(a, np.float64))
    mean = a.mean(axis=0)
    below = np.nonzero(mean < floor * a0)[0]
    last = max(int(below[0]) if below.size else len(t), 3)
    tt, aa = t[:last], a[:, :last]
    tau = fit_decay_time(tt, aa.mean(axis=0), a0)
    n = aa.shape[0]
    if n < 2:
        return RelaxationFit(tau, math.nan, float(tt[-1]), n)
    loo = np.array([fit_decay_time(tt, np.delete(aa, i, axis=0).mean(axis=0), a0) for i in range(n)])
    err = math.sqrt((n - 1) / n * float(np.sum((loo - loo.mean()) ** 2)))
    return RelaxationFit(tau, err, float(tt[-1]), n)
