"""Plain numpy implementations of the learning rules, written independently of
the Taichi kernels, straight from the equations, for the tests to compare with."""

from __future__ import annotations

import numpy as np


def periodic_diff(a, b, periods):
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    if periods is None:
        return d
    for k, p in enumerate(periods):
        if p:
            d[..., k] = d[..., k] - p * np.round(d[..., k] / p)
    return d


def bmu(w, v, periods=None):
    d2 = (periodic_diff(v[None, :], w, periods) ** 2).sum(axis=1)
    return int(np.argmin(d2))


def lattice_d2(shape, s, torus):
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W]
    sy, sx = divmod(s, W)
    dy = np.abs(yy - sy)
    dx = np.abs(xx - sx)
    if torus:
        dy = np.minimum(dy, H - dy)
        dx = np.minimum(dx, W - dx)
    return (dx ** 2 + dy ** 2).reshape(-1).astype(np.float64)


def kohonen_step(w, v, shape, sigma, eps, torus, periods=None, truncate=np.inf):
    """One step of eq. [7] with the Gaussian of eq. [9]; w is (H*W, D), returns new w."""
    w = np.asarray(w, np.float64).copy()
    s = bmu(w, v, periods)
    d2 = lattice_d2(shape, s, torus)
    h = np.exp(-d2 / (2 * sigma ** 2))
    h[d2 > (truncate * sigma) ** 2] = 0.0
    w += eps * h[:, None] * periodic_diff(v[None, :], w, periods)
    if periods is not None:
        for k, p in enumerate(periods):
            if p:
                w[:, k] = np.mod(w[:, k], p)
    return w, s
