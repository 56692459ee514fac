"""Column spacing as Stevens et al. (2013) measure it for GCAL: the fitted peak of the ring-mean spectrum.

Stevens, Law, Antolík & Bednar (2013, J. Neurosci. 33:15747), whose pinwheel densities near
pi are GCAL's result, estimate the hypercolumn distance from the Fourier spectrum of the
orientation *preference*: the amplitude ``|FFT(phi / pi - 1/2)|`` (phi in [0, pi), no window),
averaged over rings about the zero wavenumber, is fitted with Kaschube et al.'s (2010,
supplement) function -- a Gaussian on a quadratic baseline,

    A(k) = a0 exp(-(k - k_max)^2 / (2 a2^2)) + a3 + a4 k + a5 k^2        (k in cycles per map),

and ``Lambda = n / k_max`` for an n x n map; ``rho = n_pinwheels Lambda^2 / A``.

This differs from :func:`cortexsim.analysis.column_spacing` (``2 pi / <k>``, the power-weighted
mean wavenumber of the ring-*integrated* power spectrum of the selectivity-weighted field) in
where the ring's wavenumber is read: a ring-integrated spectrum weighs each ring by its
circumference, which moves its mean above the ring-mean's peak, so this Lambda is longer and
the density higher for the same pinwheels (by how much on cortexsim's maps: docs/gcal.md).
For a Gaussian random field with a narrow ring both tend to ``2 pi / k0``.

Two changes from Stevens et al.'s code, which was read, not copied: their ring ``j`` holds the
radii ``[j, j + 1)`` but is fitted as wavenumber ``j``, half a ring low -- here ring ``j`` holds
the radii that round to ``j``, so a plane wave of ``m`` cycles peaks at ``k = m``; and their fit
includes the zero wavenumber, the map's mean angle, which means nothing for an angle that wraps
-- here the fit starts at ring 1.
"""

from __future__ import annotations

import numpy as np

from cortexsim.errors import ConfigError


def ring_mean_spectrum(amplitude: np.ndarray) -> np.ndarray:
    """Mean of an fftshifted (H, W) spectrum over the rings ``round(|k|) = j``, j = 0 .. min(H, W) // 2.

    ``|k|`` in cycles per map along each axis, so a square map's ring ``j`` is ``j`` cycles across it.
    """
    a = np.asarray(amplitude, np.float64)
    H, W = a.shape
    ky = (np.arange(H) - H // 2)[:, None] * (min(H, W) / H)
    kx = (np.arange(W) - W // 2)[None, :] * (min(H, W) / W)
    ring = np.rint(np.hypot(ky, kx)).astype(int).ravel()
    n_rings = min(H, W) // 2 + 1
    inside = ring < n_rings
    sums = np.bincount(ring[inside], weights=a.ravel()[inside], minlength=n_rings)
    counts = np.bincount(ring[inside], minlength=n_rings)
    return sums / np.maximum(counts, 1)


def kaschube_function(k: np.ndarray, a0: float, k_max: float, a2: float, a3: float, a4: float,
                      a5: float) -> np.ndarray:
    """``a0 exp(-(k - k_max)^2 / (2 a2^2)) + a3 + a4 k + a5 k^2`` (Kaschube et al. 2010, supplement)."""
    k = np.asarray(k, np.float64)
    return a0 * np.exp(-((k - k_max) ** 2) / (2 * a2 ** 2)) + a3 + a4 * k + a5 * k ** 2


def fitted_peak(spectrum: np.ndarray) -> float:
    """``k_max`` of :func:`kaschube_function` fitted to a ring-mean spectrum (rings 1.., DC left out).

    Started, as Stevens et al. start it, from the largest ring's index, its height above the mean,
    width 4 rings and the mean as the baseline.  A fit that fails or puts the peak outside the
    rings (a map without a dominant wavelength) raises ConfigError.
    """
    from scipy.optimize import curve_fit

    s = np.asarray(spectrum, np.float64)
    if s.ndim != 1 or s.size < 4 or not np.all(np.isfinite(s)):
        raise ConfigError("spectrum", f"must be a finite ring-mean spectrum of >= 4 rings, got shape {s.shape}")
    k, y = np.arange(1, s.size, dtype=np.float64), s[1:]
    i = int(np.argmax(y))
    start = [y[i] - y.mean(), k[i], 4.0, y.mean(), 0.0, 0.0]
    bounds = ([0.0, k[0], 0.25, -np.inf, -np.inf, -np.inf], [np.inf, k[-1], k[-1], np.inf, np.inf, np.inf])
    try:
        params, _ = curve_fit(kaschube_function, k, y, p0=start, bounds=bounds, maxfev=20_000)
    except (RuntimeError, ValueError) as exc:
        raise ConfigError("field", f"the spectrum's peak could not be fitted ({exc}); no column spacing") from None
    return float(params[1])


def peak_fit_spacing(field: np.ndarray, periodic: bool = False) -> float:
    """Column spacing ``Lambda = n / k_max`` in px, measured as Stevens et al. (2013) do (module docstring).

    ``field``: a complex orientation field ``q exp(2i phi)`` or real angles phi (only the
    preference phi is used); ``periodic`` only checks the input as :func:`as_field` does (the
    spectrum has no window either way, as in Stevens et al.).
    """
    from cortexsim.analysis.fields import as_field

    f = as_field(field, periodic=periodic)     # refuses maps below 8 x 8 and non-finite values
    H, W = f.shape
    hue = (np.angle(f) % (2 * np.pi)) / (2 * np.pi)          # phi / pi in [0, 1)
    amplitude = np.abs(np.fft.fftshift(np.fft.fft2(hue - 0.5)))
    return float(min(H, W) / fitted_peak(ring_mean_spectrum(amplitude)))


def peak_fit_density(field: np.ndarray, periodic: bool = False) -> float:
    """Pinwheels per ``Lambda^2`` with :func:`peak_fit_spacing`'s Lambda (the pinwheels and the area as
    :func:`cortexsim.analysis.pinwheel_density` counts them)."""
    from cortexsim.analysis.pinwheels import pinwheel_density

    return pinwheel_density(field, periodic=periodic, spacing=peak_fit_spacing(field, periodic=periodic))
