"""Synthetic maps with known answers, for tests, figures and calibration.

* :func:`bandpass_field` - Gaussian random orientation map: complex white
  noise filtered by a narrow ring ``exp(-(|k| - k0)^2 / (2 sigma_k^2))`` in
  Fourier space, ``k0 = 2 pi / Lambda`` (Wolf & Geisel 1998; Kaschube et
  al. 2010 use such fields as the null model with rho ~ pi).
* :func:`bandpass_od` - the same for a real OD map.
* :func:`vortex_product_field` - ``prod_k (w - w_k)`` or its conjugate with
  ``w = x + i y``: pinwheels exactly at the ``w_k`` with charge +-1/2.
"""

from __future__ import annotations

import numpy as np


def _ring_filter(shape: tuple[int, int], wavelength: float, rel_width: float) -> np.ndarray:
    H, W = shape
    k = 2 * np.pi * np.hypot(np.fft.fftfreq(H)[:, None], np.fft.fftfreq(W)[None, :])
    k0 = 2 * np.pi / wavelength
    return np.exp(-((k - k0) ** 2) / (2 * (rel_width * k0) ** 2))


def ring_moments(shape: tuple[int, int], wavelength: float, rel_width: float = 0.1) -> tuple[float, float]:
    """Expected power-weighted <|k|> and <|k|^2> of :func:`bandpass_field` on this grid.

    Used for the analytic pinwheel density of an isotropic Gaussian field,
    ``n = <k^2> / (4 pi)`` per px^2 (Berry & Dennis 2000; Wolf & Geisel 1998),
    i.e. ``rho = n Lambda^2 = pi <k^2> / <k>^2`` with ``Lambda = 2 pi / <k>``.
    """
    H, W = shape
    k = 2 * np.pi * np.hypot(np.fft.fftfreq(H)[:, None], np.fft.fftfreq(W)[None, :])
    p = _ring_filter(shape, wavelength, rel_width) ** 2
    return float((k * p).sum() / p.sum()), float((k ** 2 * p).sum() / p.sum())


def bandpass_field(shape: tuple[int, int], wavelength: float, rel_width: float = 0.1,
                   seed: int | None = 0) -> np.ndarray:
    """Periodic complex Gaussian random field with a ring spectrum at 2 pi / wavelength (unit rms)."""
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    f = np.fft.ifft2(np.fft.fft2(noise) * _ring_filter(shape, wavelength, rel_width))
    return f / np.sqrt(np.mean(np.abs(f) ** 2))


def bandpass_od(shape: tuple[int, int], wavelength: float, rel_width: float = 0.1,
                seed: int | None = 1) -> np.ndarray:
    """Periodic real Gaussian random OD map with a ring spectrum (unit rms)."""
    rng = np.random.default_rng(seed)
    z = np.fft.ifft2(np.fft.fft2(rng.standard_normal(shape)) * _ring_filter(shape, wavelength, rel_width)).real
    return z / z.std()


def vortex_product_field(shape: tuple[int, int], zeros_yx: np.ndarray, charges: np.ndarray) -> np.ndarray:
    """``prod_k g_k`` with ``g_k = (w - w_k)`` for charge +1/2 and its conjugate for -1/2.

    ``w = x + i y`` (x = column, y = row).  Each factor is normalised by
    ``1 + |w - w_k|`` so far-away factors do not dominate the dynamic range
    (this changes only the modulus, never the phase or the zeros).
    """
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    w = xx + 1j * yy
    f = np.ones(shape, dtype=complex)
    for (y0, x0), c in zip(np.asarray(zeros_yx, float), charges):
        d = w - (x0 + 1j * y0)
        f *= (d if c > 0 else np.conj(d)) / (1 + np.abs(d))
    return f


def plane_wave_od(shape: tuple[int, int], cycles_y: int, cycles_x: int, phase: float = 0.0) -> np.ndarray:
    """Periodic OD stripes ``cos(2 pi (n_y y / H + n_x x / W) + phase)``."""
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    return np.cos(2 * np.pi * (cycles_y * yy / H + cycles_x * xx / W) + phase)
