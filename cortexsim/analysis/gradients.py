"""Spatial derivatives of maps, periodic (spectral) or not (finite differences).

On the torus derivatives are taken in Fourier space, ``d/dx <-> i k_x``,
which is exact for every plane wave the grid can hold (central differences
would shrink k to sin(k) and bend gradient directions).  Non-periodic maps
use second-order central differences (:func:`numpy.gradient`).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import map_coordinates


def derivatives(a: np.ndarray, periodic: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Return (d a/dx, d a/dy) with x = column, y = row, in units per pixel."""
    if not periodic:
        dy, dx = np.gradient(a)
        return dx, dy
    H, W = a.shape
    ky = 2 * np.pi * np.fft.fftfreq(H)[:, None]
    kx = 2 * np.pi * np.fft.fftfreq(W)[None, :]
    # The Nyquist mode's derivative is not defined for a real signal; drop it.
    if H % 2 == 0:
        ky[H // 2] = 0
    if W % 2 == 0:
        kx[:, W // 2] = 0
    A = np.fft.fft2(a)
    dx, dy = np.fft.ifft2(1j * kx * A), np.fft.ifft2(1j * ky * A)
    if not np.iscomplexobj(a):
        dx, dy = dx.real, dy.real
    return dx, dy


def orientation_gradient(field: np.ndarray, periodic: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Gradient of the preferred orientation, ``grad phi = Im(grad f / f) / 2``.

    With ``f = q exp(2i phi)``, ``grad log f = grad q / q + 2i grad phi``, so
    the imaginary part isolates phi whatever q does.  Undefined (inf) at
    pinwheels, where f = 0.  Units: radians per pixel.
    """
    fx, fy = derivatives(field, periodic)
    with np.errstate(divide="ignore", invalid="ignore"):
        gx = 0.5 * np.imag(fx / field)
        gy = 0.5 * np.imag(fy / field)
    return gx, gy


def sample(a: np.ndarray, points: np.ndarray, periodic: bool = True) -> np.ndarray:
    """Bilinear sample of map ``a`` at float (row, col) points (n, 2)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    mode = "grid-wrap" if periodic else "nearest"
    if np.iscomplexobj(a):
        return (map_coordinates(a.real, pts.T, order=1, mode=mode)
                + 1j * map_coordinates(a.imag, pts.T, order=1, mode=mode))
    return map_coordinates(a, pts.T, order=1, mode=mode)
