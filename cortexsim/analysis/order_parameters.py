"""Order parameters of the flat-to-buckled phase transition (docs/phase_transition.md).

A sheet of prototypes w(r) = (x(r), y(r), c(r)) on an H x W lattice is *flat*
when the columnar component c (the third input dimension, orientation or ocular
dominance) is constant.  Above the critical spread s* of that input dimension it
buckles (Ritter & Schulten 1988; Obermayer, Blasdel & Schulten 1992):

* :func:`columnar_rms`         rms of c about its sheet mean, sqrt(<(c - <c>)^2>);
  for c = A sin(k.r) it is A / sqrt(2), so :func:`columnar_amplitude` returns
  sqrt(2) * rms, the amplitude of the equivalent single mode.
* :func:`columnar_spectrum`    |c_k|^2 over the sheet's Fourier modes, with the
  mode index n = (n_y, n_x) giving the wavevector k = 2 pi (n_y/H, n_x/W).
* :func:`peak_wavelength`      2 pi / |k| at the peak of that spectrum.
* :func:`fluctuation_variance` temporal variance of c, averaged over the sheet,
  over late-phase snapshots at fixed parameters; below threshold it is the
  variance of the reversible fluctuations, which diverges like 1/(s*^2 - s^2).
* :func:`mode_power`           the time-averaged power in the shell of modes
  around the critical wavenumber k* = sqrt(2)/sigma_h (the unstable mode).
* :func:`fold_count`           number of folds: connected sheet regions where the
  Jacobian of the in-plane map r -> (x, y) has the minority sign (each such
  region is bounded by lines where det J changes sign).

Everything takes plain numpy arrays, so it is usable on any weights.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import ndimage


def _check_field(c: np.ndarray) -> np.ndarray:
    a = np.asarray(c, dtype=np.float64)
    if a.ndim != 2:
        raise ValueError(f"a columnar field must be 2-D (H, W), got shape {a.shape}")
    return a


def columnar_field(weights: np.ndarray, components: int | Sequence[int] = -1) -> np.ndarray:
    """The columnar component(s) of (H, W, D) weights: (H, W) for one index,
    (H, W, m) for several (e.g. (2, 3) for q cos2phi, q sin2phi)."""
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 3:
        raise ValueError(f"weights must be (H, W, D), got shape {w.shape}")
    return w[..., components] if isinstance(components, (int, np.integer)) else w[..., list(components)]


def columnar_rms(c: np.ndarray) -> float:
    """sqrt(<|c - <c>|^2>) over the sheet; c is (H, W) or (H, W, m) (vector rms)."""
    a = np.asarray(c, dtype=np.float64)
    a = a[..., None] if a.ndim == 2 else a
    d = a - a.mean(axis=(0, 1))
    return float(np.sqrt(np.mean(np.sum(d ** 2, axis=-1))))


def columnar_amplitude(c: np.ndarray) -> float:
    """sqrt(2) * rms: the amplitude A of a single mode A sin(k.r) with that rms."""
    return float(np.sqrt(2.0) * columnar_rms(c))


def columnar_spectrum(c: np.ndarray) -> np.ndarray:
    """Power |c_k|^2 / (H W)^2 of the mean-free field, fftshift-ed so that the
    zero mode sits at index (H//2, W//2).  Normalised so that its sum is the
    mean square <(c - <c>)^2> (Parseval).  For (H, W, m) the components' powers add."""
    a = np.asarray(c, dtype=np.float64)
    a = a[..., None] if a.ndim == 2 else a
    a = a - a.mean(axis=(0, 1))
    h, w = a.shape[:2]
    f = np.fft.fft2(a, axes=(0, 1))
    p = np.sum(np.abs(f) ** 2, axis=-1) / (h * w) ** 2
    return np.fft.fftshift(p)


def wavenumbers(shape: tuple[int, int]) -> np.ndarray:
    """|k| (radians per lattice unit) of each mode, laid out as :func:`columnar_spectrum`."""
    h, w = shape
    ky = np.fft.fftshift(np.fft.fftfreq(h)) * 2 * np.pi
    kx = np.fft.fftshift(np.fft.fftfreq(w)) * 2 * np.pi
    return np.hypot(ky[:, None], kx[None, :])


def peak_wavelength(c: np.ndarray, half_width: float = 0.5) -> float:
    """Wavelength 2 pi / k_peak of the dominant columnar mode, in lattice units.

    On a finite sheet the modes are discrete, k = 2 pi |n| / L.  To get a
    wavelength between them, k_peak is the power-weighted mean of |k| over the
    modes whose power is at least ``half_width`` times the maximum (with
    ``half_width=1`` it is the single strongest mode).  NaN for a flat field.
    """
    p = columnar_spectrum(c)
    k = wavenumbers(p.shape)
    p[k == 0] = 0.0
    top = p.max()
    if not top > 0:
        return float("nan")
    sel = p >= half_width * top
    k_peak = float(np.sum(p[sel] * k[sel]) / np.sum(p[sel]))
    return 2 * np.pi / k_peak


def mode_power(snapshots: Sequence[np.ndarray], k_center: float, rel_band: float = 0.25) -> float:
    """Time average of the power in the modes with | |k| / k_center - 1 | <= rel_band.

    Below threshold the unstable mode's amplitude a_k(t) fluctuates about 0, so
    this is its variance <|a_k|^2>, which the linear theory predicts grows like
    1 / (s*^2 - s^2) (an Ornstein-Uhlenbeck mode whose restoring rate vanishes at s*).
    """
    if len(snapshots) == 0:
        raise ValueError("mode_power needs at least one snapshot")
    total = 0.0
    for c in snapshots:
        p = columnar_spectrum(c)
        k = wavenumbers(p.shape)
        total += float(p[np.abs(k / k_center - 1) <= rel_band].sum())
    return total / len(snapshots)


def fluctuation_variance(snapshots: Sequence[np.ndarray]) -> float:
    """Temporal variance of the columnar field, averaged over the sheet:
    (1/N) sum_r Var_t[c(r, t)] over the given late-phase snapshots at fixed parameters.

    Below threshold c fluctuates about the flat state and this is <c^2>; above it,
    the variance about the (slowly drifting) buckled pattern.  Needs >= 2 snapshots.
    """
    if len(snapshots) < 2:
        raise ValueError("fluctuation_variance needs at least 2 snapshots")
    stack = np.stack([np.asarray(c, np.float64) for c in snapshots])
    stack = stack[..., None] if stack.ndim == 3 else stack
    return float(np.mean(np.sum(stack.var(axis=0), axis=-1)))


def _wrap(d: np.ndarray, period: float | None) -> np.ndarray:
    """Minimal-image difference for a periodic coordinate (period None: unchanged)."""
    if not period:
        return d
    return (d + period / 2) % period - period / 2


def jacobian_determinant(weights: np.ndarray, periods: Sequence[float | None] = (None, None),
                         torus: bool = True) -> np.ndarray:
    """det of d(x, y)/d(col, row) per lattice plaquette, by forward differences.

    ``periods``: the periods of x and y (None: not periodic), so that a map that
    wraps around a periodic retina has no spurious jump.  On a torus sheet the
    differences wrap around the sheet too (shape (H, W)); on a plane (H-1, W-1).
    """
    w = np.asarray(weights, dtype=np.float64)
    x, y = w[..., 0], w[..., 1]
    if torus:
        def fwd(a, axis, per):
            return _wrap(np.roll(a, -1, axis=axis) - a, per)
        x_c, y_c = fwd(x, 1, periods[0]), fwd(y, 1, periods[1])
        x_r, y_r = fwd(x, 0, periods[0]), fwd(y, 0, periods[1])
    else:
        x_c = _wrap(np.diff(x, axis=1), periods[0])[:-1, :]
        y_c = _wrap(np.diff(y, axis=1), periods[1])[:-1, :]
        x_r = _wrap(np.diff(x, axis=0), periods[0])[:, :-1]
        y_r = _wrap(np.diff(y, axis=0), periods[1])[:, :-1]
    return x_c * y_r - x_r * y_c


def label_regions(mask: np.ndarray, torus: bool) -> tuple[np.ndarray, int]:
    """Connected components (4-connectivity), joined across the edges of a torus."""
    lab, n = ndimage.label(mask)
    if not torus or n == 0:
        return lab, n
    parent = np.arange(n + 1)

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for a, b in ((lab[0, :], lab[-1, :]), (lab[:, 0], lab[:, -1])):
        for i, j in zip(a, b):
            if i and j:
                ri, rj = find(int(i)), find(int(j))
                if ri != rj:
                    parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([find(i) for i in range(n + 1)])
    uniq, inv = np.unique(roots, return_inverse=True)
    return inv[lab], len(uniq) - 1


@dataclass(frozen=True)
class Folds:
    """Result of :func:`folds`: ``count`` regions of reversed orientation covering
    ``fraction`` of the sheet; ``det`` is the Jacobian determinant field."""

    count: int
    fraction: float
    det: np.ndarray


def folds(weights: np.ndarray, periods: Sequence[float | None] = (None, None), torus: bool = True,
          min_size: int = 1) -> Folds:
    """Folds of the in-plane map: regions where det J has the minority sign.

    A map that is a mirror image everywhere has no fold, hence the minority
    sign.  Regions smaller than ``min_size`` plaquettes are ignored (a single
    plaquette flipped by noise is not a fold).
    """
    det = jacobian_determinant(weights, periods, torus)
    major = 1.0 if np.sum(det > 0) >= np.sum(det < 0) else -1.0
    reversed_ = det * major < 0
    lab, n = label_regions(reversed_, torus)
    if n == 0:
        return Folds(0, 0.0, det)
    sizes = np.bincount(lab.ravel())[1:]
    return Folds(int(np.sum(sizes >= min_size)), float(reversed_.mean()), det)


def fold_count(weights: np.ndarray, periods: Sequence[float | None] = (None, None), torus: bool = True,
               min_size: int = 1) -> int:
    """Number of folds (see :func:`folds`)."""
    return folds(weights, periods, torus, min_size).count


def shell_spectrum(snapshots: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Time-averaged power per mode in shells of equal |n|^2 (square sheets).

    Returns (k, P): the shells' wavenumbers and the mean power of one mode of
    each shell, averaged over the snapshots and the shell's modes (k = 0 left out).
    """
    p = np.mean([columnar_spectrum(c) for c in snapshots], axis=0)
    h, w = p.shape
    if h != w:
        raise ValueError(f"shell_spectrum needs a square sheet, got {h}x{w}")
    ny, nx = np.mgrid[0:h, 0:w]
    n2 = (ny - h // 2) ** 2 + (nx - w // 2) ** 2
    shells = np.unique(n2[n2 > 0])
    power = np.array([p[n2 == q].mean() for q in shells])
    return 2 * np.pi * np.sqrt(shells) / h, power


def critical_modes(variances: Sequence[float], spectra: Sequence[np.ndarray]) -> np.ndarray:
    """Per shell, the input variance zeta_k at which that mode would go unstable.

    Below threshold each mode is an Ornstein-Uhlenbeck process with noise
    proportional to zeta = <z^2> (times a k-dependent shape f(k) set by the
    neighbourhood function) and restoring rate proportional to 1 - zeta/zeta_k,
    so  zeta / P_k(zeta) = C_k (1 - zeta / zeta_k)  is linear in zeta: a straight-
    line fit over the below-threshold runs gives zeta_k = -intercept / slope,
    independently of f(k) (which biases the raw spectrum's peak towards long
    wavelengths).  The critical mode is the one with the smallest zeta_k;
    the theory says zeta_k = zeta* / g(k), g(k) = x e^(1 - x), x = k^2 sigma^2 / 2.

    ``spectra``: one shell-power array per run (same shells).  Returns zeta_k
    per shell (inf where the fit shows no instability).
    """
    z = np.asarray(variances, dtype=np.float64)
    P = np.asarray(spectra, dtype=np.float64)
    if P.ndim != 2 or P.shape[0] != z.size or z.size < 2:
        raise ValueError("need one spectrum per variance, at least two runs")
    out = np.full(P.shape[1], np.inf)
    for j in range(P.shape[1]):
        slope, icpt = np.polyfit(z, z / P[:, j], 1)
        if slope < 0 < icpt:
            out[j] = -icpt / slope
    return out


def critical_wavenumber(k: np.ndarray, zeta_k: np.ndarray) -> tuple[float, float]:
    """(k*, zeta*) at the minimum of zeta_k: a parabola in k through the three
    lowest shells around it, fitted to 1/zeta_k (proportional to g(k), smooth at its maximum)."""
    inv = 1.0 / np.asarray(zeta_k, dtype=np.float64)
    i = int(np.argmax(inv))
    if 0 < i < len(k) - 1:
        c = np.polyfit(k[i - 1:i + 2], inv[i - 1:i + 2], 2)
        if c[0] < 0:
            kp = -c[1] / (2 * c[0])
            return float(kp), float(1.0 / np.polyval(c, kp))
    return float(k[i]), float(1.0 / inv[i])


# --------------------------------------------------------- critical point from the amplitude
def ordered_points(p: np.ndarray, amplitude: np.ndarray, p_max: float,
                   fraction: float = 0.1) -> np.ndarray:
    """Mask of the sweep points in the ordered (buckled) state near onset: the static
    order parameter exceeds ``fraction`` of its largest value in the sweep and p <= p_max
    (farther out the bounded columnar component saturates and the expansion fails)."""
    p, amplitude = np.asarray(p, float), np.asarray(amplitude, float)
    if p.shape != amplitude.shape or p.ndim != 1:
        raise ValueError(f"p and amplitude must be 1-D of one length, got {p.shape} and {amplitude.shape}")
    return (amplitude > fraction * amplitude.max()) & (p <= p_max * (1 + 1e-12))


def fit_sqrt_onset(p: np.ndarray, amplitude: np.ndarray) -> tuple[float, float]:
    """Supercritical (square-root) law A^2 = a (p^2 - p*^2), least squares in (p^2, A^2);
    returns (p*, a).  Pass only ordered points (:func:`ordered_points`)."""
    p, amplitude = np.asarray(p, float), np.asarray(amplitude, float)
    if p.size < 2:
        raise ValueError("need at least 2 ordered points to fit the square-root law")
    a, b = np.polyfit(p ** 2, amplitude ** 2, 1)
    if a <= 0 or b >= 0:
        return float("nan"), float(a)
    return float(np.sqrt(-b / a)), float(a)


def fit_landau_onset(p: np.ndarray, amplitude: np.ndarray) -> tuple[float, float, float]:
    """Amplitude equation to next order: p^2 = p*^2 + beta A^2 + gamma A^4.

    The stationary states of the Landau expansion dA/dt = r A - b A^3 - c A^5 with
    r proportional to p^2 - p*^2 (docs/phase_transition.md).  beta > 0 with gamma ~ 0 is
    the square-root law; beta < 0 < gamma a weakly first-order (subcritical) onset, where a
    square-root fit lands low.  Linear in (p*^2, beta, gamma): ordinary least squares.
    Returns (p*, beta, gamma); p* is NaN when the fitted p*^2 is not positive.
    Pass only ordered points (:func:`ordered_points`).
    """
    p, amplitude = np.asarray(p, float), np.asarray(amplitude, float)
    if p.size < 3:
        raise ValueError("need at least 3 ordered points to fit the Landau onset")
    A2 = amplitude ** 2
    (ps2, beta, gamma), *_ = np.linalg.lstsq(np.c_[np.ones_like(A2), A2, A2 ** 2], p ** 2, rcond=None)
    return (float(np.sqrt(ps2)) if ps2 > 0 else float("nan")), float(beta), float(gamma)
