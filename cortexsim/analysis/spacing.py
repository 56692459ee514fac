"""Column spacing Lambda: global (power spectrum) and local (Morlet wavelets).

Global: ``Lambda = 2 pi / <k>`` with the ring's power-weighted mean
wavenumber ``<k> = sum_k |k| P(k) / sum_k P(k)``, ``P(k) = |FFT(m - mean m)|^2``,
the sums running over the modes of the ring: the contiguous band of radial
bins around the spectral peak with at least 1/4 of the peak's ring-integrated
power (cf. Kaschube et al. 2010, SOM).  Restricting to the ring matters for
maps given as angles only: ``exp(2i phi)`` is singular at pinwheels and has
power-law tails that would bias an all-mode mean by ~25% (measured).  Non-periodic maps are tapered with a Hann window first,
so the edges do not leak power along the axes.

Local: a bank of Morlet wavelets (Kaschube et al. 2002, 2010 use the same
construction) ``psi_{s,theta}(x) = exp(i k_s e_theta . x) exp(-|x|^2 / 2 sigma_s^2)``
with ``k_s = 2 pi / Lambda_s`` and ``sigma_s = Lambda_s`` (one wavelength).
At each pixel the modulus is averaged over orientations and the local
spacing is the scale of largest mean modulus (parabolic peak interpolation
in log scale); the map's local spacing is the median over pixels.
"""

from __future__ import annotations

import numpy as np

from cortexsim.errors import ConfigError

#: A map whose radially integrated spectrum peaks less than this factor above
#: its median has no dominant wavelength (e.g. white noise) - Lambda is refused.
#: Measured: white noise peaks at 2.5-3.6x (16-256 px maps), band-pass maps
#: with rings up to 50% wide at 6.5x and more (even with 30% added noise).
MIN_PEAK_CONTRAST = 5.0

#: Fraction of the peak's ring-integrated power that delimits the ring.
RING_LEVEL = 0.25


def _prepared(m: np.ndarray, periodic: bool) -> np.ndarray:
    a = np.asarray(m)
    a = a - a.mean()
    if not periodic:
        H, W = a.shape
        a = a * np.outer(np.hanning(H), np.hanning(W))
    return a


def wavenumbers(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(ky, kx) grids in radians per pixel, FFT order."""
    H, W = shape
    return (2 * np.pi * np.fft.fftfreq(H)[:, None] * np.ones((1, W)),
            2 * np.pi * np.fft.fftfreq(W)[None, :] * np.ones((H, 1)))


def power_spectrum(m: np.ndarray, periodic: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """2-D power spectrum ``|FFT(m - mean)|^2`` (fftshifted) and its (ky, kx) axes (rad/px).

    For a complex orientation field this is not symmetric under k -> -k.
    A good map shows an annulus (Obermayer & Blasdel 1993; Erwin et al. 1995).
    """
    a = _prepared(m, periodic)
    p = np.abs(np.fft.fft2(a)) ** 2
    H, W = a.shape
    return (np.fft.fftshift(p), np.fft.fftshift(2 * np.pi * np.fft.fftfreq(H)),
            np.fft.fftshift(2 * np.pi * np.fft.fftfreq(W)))


def radial_spectrum(m: np.ndarray, periodic: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Ring-integrated power ``P(k)`` in bins of width ``2 pi / max(H, W)`` (rad/px).

    Returns (bin-centre wavenumbers, power per bin), DC excluded.
    """
    a = _prepared(m, periodic)
    p = np.abs(np.fft.fft2(a)) ** 2
    ky, kx = wavenumbers(a.shape)
    k = np.hypot(ky, kx)
    dk = 2 * np.pi / max(a.shape)
    kmax = np.pi * np.sqrt(2)
    edges = np.arange(0.5 * dk, kmax + dk, dk)
    power, _ = np.histogram(k, bins=edges, weights=p)
    return 0.5 * (edges[1:] + edges[:-1]), power


def _spectrum_checked(m: np.ndarray, periodic: bool, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = _prepared(m, periodic)
    p = np.abs(np.fft.fft2(a)) ** 2
    total = p.sum()
    if not np.isfinite(total) or total == 0:
        raise ConfigError(name, "map has no structure (zero power at every non-zero wavenumber)")
    kc, prad = radial_spectrum(m, periodic)
    contrast = prad.max() / max(np.median(prad[prad > 0]) if np.any(prad > 0) else 0, 1e-300)
    if contrast < MIN_PEAK_CONTRAST:
        raise ConfigError(name, f"map has no dominant wavelength (spectral peak only {contrast:.1f}x the "
                                f"median, need {MIN_PEAK_CONTRAST}); column spacing is undefined")
    ky, kx = wavenumbers(a.shape)
    return p, np.hypot(ky, kx), prad


def column_spacing(field: np.ndarray, periodic: bool = True) -> float:
    """Column spacing ``Lambda = 2 pi / <k>`` in pixels (see module docstring).

    ``field``: complex orientation field ``q exp(2i phi)``, real angles (converted
    with ``exp(2i phi)``), or pass an OD map via :func:`od_spacing`.
    """
    from cortexsim.analysis.fields import as_field

    f = as_field(field, periodic=periodic)
    return _mean_wavelength(f, periodic, "field")


def od_spacing(od: np.ndarray, periodic: bool = True) -> float:
    """Ocular-dominance column spacing (full period, both eyes' bands) ``2 pi / <k>`` in px."""
    from cortexsim.analysis.fields import as_real_map

    return _mean_wavelength(as_real_map(od, periodic=periodic), periodic, "od")


def ring_band(m: np.ndarray, periodic: bool = True) -> tuple[float, float]:
    """Wavenumber band (k_lo, k_hi) of the spectral ring: the contiguous radial bins
    around the peak whose ring-integrated power is at least ``RING_LEVEL`` x peak."""
    kc, prad = radial_spectrum(m, periodic)
    i = int(np.argmax(prad))
    lo = hi = i
    while lo > 0 and prad[lo - 1] >= RING_LEVEL * prad[i]:
        lo -= 1
    while hi < len(prad) - 1 and prad[hi + 1] >= RING_LEVEL * prad[i]:
        hi += 1
    half = 0.5 * (kc[1] - kc[0])
    return float(kc[lo] - half), float(kc[hi] + half)


def _mean_wavelength(a: np.ndarray, periodic: bool, name: str) -> float:
    p, k, _ = _spectrum_checked(a, periodic, name)
    k_lo, k_hi = ring_band(a, periodic)
    ring = (k >= k_lo) & (k < k_hi)
    mean_k = float((k[ring] * p[ring]).sum() / p[ring].sum())
    return 2 * np.pi / mean_k


def peak_wavelength(m: np.ndarray, periodic: bool = True) -> float:
    """Wavelength ``2 pi / k_peak`` of the radial spectrum's maximum (parabolic interpolation)."""
    kc, prad = radial_spectrum(m, periodic)
    i = int(np.argmax(prad))
    if 0 < i < len(prad) - 1:
        y0, y1, y2 = np.log(prad[i - 1:i + 2] + 1e-300)
        den = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        k = kc[i] + np.clip(shift, -0.5, 0.5) * (kc[1] - kc[0])
    else:
        k = kc[i]
    return float(2 * np.pi / k)


def morlet_bank_response(m: np.ndarray, scales_px: np.ndarray, n_orient: int = 8,
                         periodic: bool = True) -> np.ndarray:
    """Orientation-averaged Morlet modulus ``A[s, y, x]`` for each scale (see module docstring).

    Filtering is done in Fourier space: the wavelet's transform is the Gaussian
    ``exp(-sigma_s^2 |k - k_s e_theta|^2 / 2)``, peak 1, so a plane wave of
    wavelength Lambda_s gives modulus = its amplitude at that scale.  For a
    complex field the orientations cover 0..2 pi (its spectrum is not
    symmetric); for a real map 0..pi suffices.
    """
    a = np.asarray(m)
    a = a - a.mean()
    H, W = a.shape
    pad = 0 if periodic else int(np.ceil(max(scales_px)))
    if pad:
        a = np.pad(a, pad, mode="reflect")
    A = np.fft.fft2(a)
    ky, kx = wavenumbers(a.shape)
    span = 2 * np.pi if np.iscomplexobj(a) else np.pi
    out = np.empty((len(scales_px), H, W))
    for n, lam in enumerate(scales_px):
        ks, sigma = 2 * np.pi / lam, lam
        acc = np.zeros(a.shape)
        for theta in np.arange(n_orient) * span / n_orient:
            g = np.exp(-0.5 * sigma ** 2 * ((kx - ks * np.cos(theta)) ** 2 + (ky - ks * np.sin(theta)) ** 2))
            acc += np.abs(np.fft.ifft2(A * g))
        acc /= n_orient
        out[n] = acc[pad:pad + H, pad:pad + W] if pad else acc
    return out


def local_column_spacing(m: np.ndarray, periodic: bool = True, scales_px: np.ndarray | None = None,
                         n_orient: int = 8) -> np.ndarray:
    """Local column spacing map (px) from a Morlet bank (see module docstring).

    ``scales_px`` defaults to 24 log-spaced wavelengths between 0.5 and 2 times
    the global spectral spacing.
    """
    a = np.asarray(m)
    if scales_px is None:
        lam0 = _mean_wavelength(a - a.mean(), periodic, "map")
        scales_px = lam0 * np.geomspace(0.5, 2.0, 24)
    scales_px = np.asarray(scales_px, dtype=float)
    resp = morlet_bank_response(a, scales_px, n_orient=n_orient, periodic=periodic)
    i = np.argmax(resp, axis=0)
    logs = np.log(scales_px)
    inner = np.clip(i, 1, len(scales_px) - 2)
    y0 = np.take_along_axis(resp, (inner - 1)[None], 0)[0]
    y1 = np.take_along_axis(resp, inner[None], 0)[0]
    y2 = np.take_along_axis(resp, (inner + 1)[None], 0)[0]
    den = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(den != 0, 0.5 * (y0 - y2) / den, 0.0)
    shift = np.where((i == inner), np.clip(shift, -0.5, 0.5), 0.0)
    step = logs[1] - logs[0]
    return np.exp(logs[i] + shift * step)
