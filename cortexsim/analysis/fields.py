"""Input handling shared by every analysis: turning maps into complex fields.

An orientation map is handled as the complex field ``f = q * exp(2i*phi)``
(Swindale 1982; Obermayer & Blasdel 1993): the factor 2 makes the 180-degree
periodic orientation ``phi`` a single-valued phase, and ``q`` (the
orientation selectivity) is the modulus.  A real array is read as angles
``phi`` in radians and converted with ``q = 1``.

Every analysis first calls :func:`as_field` / :func:`as_real_map`, so bad
input (NaN, wrong shape, no structure, a non-periodic map analysed as
periodic) is refused here with a :class:`~cortexsim.errors.ConfigError`
that says what is wrong, instead of turning into a silent number later.
"""

from __future__ import annotations

import numpy as np

from cortexsim.errors import ConfigError

#: Smallest map side we accept: the plaquette and gradient stencils need a
#: few pixels, and a spectrum from fewer than 8 samples has no ring at all.
MIN_SIDE = 8

#: A map is called non-periodic when the rms jump across opposite edges is
#: this many times the rms jump between interior neighbours.  For a smooth
#: periodic map both are the same statistic (ratio ~1); for a cropped map
#: with column spacing Lambda the edge jump is that of independent values,
#: ~ Lambda / (sqrt(2)*pi) times larger (~5 for Lambda = 16 px).
PERIODICITY_JUMP_RATIO = 2.5


def _check_array(arr: np.ndarray, name: str) -> None:
    if arr.ndim != 2:
        raise ConfigError(name, f"must be a 2-D (H, W) map, got shape {arr.shape}")
    if min(arr.shape) < MIN_SIDE:
        raise ConfigError(name, f"map must be at least {MIN_SIDE}x{MIN_SIDE} pixels, got {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ConfigError(name, f"contains {int(bad.sum())} NaN/inf values; analyses need a finite map")


def _check_structure(arr: np.ndarray, name: str) -> None:
    spread = float(np.std(arr))
    scale = max(1.0, float(np.abs(np.mean(arr))))
    if spread <= 1e-10 * scale:
        raise ConfigError(name, "map has no structure (it is constant); its column spacing, "
                                "pinwheels and contours are undefined")


def edge_jump_ratio(arr: np.ndarray) -> float:
    """Ratio of the rms jump across opposite edges to the rms interior jump.

    ``max over axes of rms(a[-1] - a[0]) / rms(a[i+1] - a[i])``; ~1 for a
    periodic map, large for a map cut out of a bigger one.
    """
    ratios = []
    for axis in (0, 1):
        interior = np.diff(arr, axis=axis)
        wrap = np.take(arr, [0], axis=axis) - np.take(arr, [-1], axis=axis)
        rms_in = np.sqrt(np.mean(np.abs(interior) ** 2))
        rms_wrap = np.sqrt(np.mean(np.abs(wrap) ** 2))
        ratios.append(np.inf if rms_in == 0 and rms_wrap > 0 else
                      (1.0 if rms_in == 0 else rms_wrap / rms_in))
    return float(max(ratios))


def check_periodic(arr: np.ndarray, name: str) -> None:
    """Refuse a map analysed as periodic whose opposite edges do not match."""
    ratio = edge_jump_ratio(arr)
    if ratio > PERIODICITY_JUMP_RATIO:
        raise ConfigError(name, f"map does not look periodic: the jump across opposite edges is "
                                f"{ratio:.1f}x the interior jump (limit {PERIODICITY_JUMP_RATIO}); "
                                f"analyse it with periodic=False")


def as_field(field_or_phi: np.ndarray, periodic: bool = True, name: str = "field") -> np.ndarray:
    """Return the complex orientation field ``q*exp(2i*phi)`` of a map, validated.

    A complex array is taken as the field itself; a real array is read as
    preferred angles ``phi`` in radians (any real value, period pi) and
    converted to ``exp(2i*phi)``.
    """
    arr = np.asarray(field_or_phi)
    if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ConfigError(name, f"must be a numeric array, got dtype {arr.dtype}")
    _check_array(arr, name)
    field = arr.astype(np.complex128) if np.iscomplexobj(arr) else np.exp(2j * arr.astype(np.float64))
    _check_structure(field, name)
    if np.all(np.abs(field) == 0):
        raise ConfigError(name, "field is zero everywhere; orientation is undefined")
    if periodic:
        check_periodic(field, name)
    return field


def as_real_map(arr_like: np.ndarray, periodic: bool = True, name: str = "od") -> np.ndarray:
    """Return a validated real map (ocular dominance ``z``), mean removed.

    The OD border is the zero contour of ``z``; we subtract the mean so that
    a map coded e.g. in [0, 1] still has its border between the two eyes'
    domains (a map that is already balanced is unchanged).
    """
    arr = np.asarray(arr_like)
    if np.iscomplexobj(arr):
        raise ConfigError(name, "ocular dominance must be a real map")
    _check_array(arr, name)
    arr = arr.astype(np.float64)
    _check_structure(arr, name)
    if periodic:
        check_periodic(arr, name)
    return arr - arr.mean()


def orientation(field: np.ndarray) -> np.ndarray:
    """Preferred orientation ``phi = arg(f)/2`` in [0, pi)."""
    return np.mod(np.angle(field) / 2.0, np.pi)


def maps_from_weights(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split SOM / elastic-net weights of shape (H, W, 5) into (field, od).

    Features are ordered ``(x, y, q*cos(2phi), q*sin(2phi), z)``
    (Obermayer et al. 1992), so ``field = w[..., 2] + 1j*w[..., 3]`` and
    ``od = w[..., 4]``.
    """
    w = np.asarray(weights)
    if w.ndim != 3 or w.shape[-1] < 5:
        raise ConfigError("weights", f"must have shape (H, W, 5) = (x, y, q cos2phi, q sin2phi, z), got {w.shape}")
    field = w[..., 2].astype(np.float64) + 1j * w[..., 3].astype(np.float64)
    od = w[..., 4].astype(np.float64)
    return field, od


def retinotopy_from_weights(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the (x, y) receptive-field position maps from (H, W, >=2) weights."""
    w = np.asarray(weights)
    if w.ndim != 3 or w.shape[-1] < 2:
        raise ConfigError("weights", f"must have shape (H, W, >=2), got {w.shape}")
    return w[..., 0].astype(np.float64), w[..., 1].astype(np.float64)
