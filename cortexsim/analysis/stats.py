"""``analyse_map``: every map statistic in one JSON-serialisable dict."""

from __future__ import annotations

import numpy as np

from cortexsim.analysis.contours import crossing_angle_histogram, crossing_angles, pinwheel_od_position
from cortexsim.analysis.fields import as_field, as_real_map
from cortexsim.analysis.pinwheels import match_points, pinwheels_by_contours, pinwheels_by_winding
from cortexsim.analysis.retinotopy import retinotopy_regularity
from cortexsim.analysis.selectivity import selectivity_statistics
from cortexsim.analysis.spacing import (
    column_spacing, local_column_spacing, od_spacing, peak_wavelength, radial_spectrum,
)
from cortexsim.analysis.zones import zone_statistics
from cortexsim.errors import ConfigError


def _undefined(reason: str) -> dict:
    return {"value": None, "reason": reason}


def _pinwheel_stats(f: np.ndarray, periodic: bool, lam: float | None, pixel_size_mm: float | None) -> tuple[dict, np.ndarray]:
    pw = pinwheels_by_contours(f, periodic)
    pw_w = pinwheels_by_winding(f, periodic)
    H, W = f.shape
    area = H * W if periodic else (H - 1) * (W - 1)
    idx, dist = match_points(pw, pw_w, f.shape if periodic else None, max_dist=1.0)
    agree = bool(len(pw) == len(pw_w) and np.all(idx >= 0) and np.all(pw[:, 2] == pw_w[np.maximum(idx, 0), 2]))
    out = {
        "count": int(len(pw)), "count_positive": int(np.sum(pw[:, 2] > 0)),
        "count_negative": int(np.sum(pw[:, 2] < 0)), "net_charge": float(pw[:, 2].sum()),
        "count_winding_method": int(len(pw_w)), "methods_agree": agree,
        "area_px2": float(area),
        "density_per_px2": float(len(pw) / area),
        "density_per_mm2": None if pixel_size_mm is None else float(len(pw) / (area * pixel_size_mm ** 2)),
        "density_per_hypercolumn": None if lam is None else float(len(pw) * lam ** 2 / area),
        "positions": pw.tolist(),
    }
    if lam is None:
        out["reason"] = "column spacing undefined, so density per hypercolumn is undefined"
    return out, pw


def analyse_map(phi_or_field: np.ndarray, od: np.ndarray | None = None, periodic: bool = True,
                pixel_size_mm: float | None = None, retinotopy: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    """All statistics of an orientation map (and optional OD / retinotopic maps).

    Parameters
    ----------
    phi_or_field: complex field ``q exp(2i phi)`` or real angles (rad) (H, W).
    od: ocular dominance ``z`` (H, W) or None.
    periodic: the maps live on a torus.
    pixel_size_mm: cortical size of a pixel, for spacings in mm and density per mm^2.
    retinotopy: optional ``(x, y)`` receptive-field position maps.

    Bad input (NaN, constant map, non-periodic map with ``periodic=True``)
    raises :class:`~cortexsim.errors.ConfigError`; a statistic the map does
    not define is None with a ``reason`` key next to it.  Values are plain
    Python floats / ints / lists (JSON-serialisable).
    """
    from_angles = not np.iscomplexobj(np.asarray(phi_or_field))
    f = as_field(phi_or_field, periodic=periodic, name="orientation map")
    stats: dict = {"shape": [int(s) for s in f.shape], "periodic": bool(periodic),
                   "pixel_size_mm": None if pixel_size_mm is None else float(pixel_size_mm)}
    try:
        lam = column_spacing(f, periodic)
        spacing = {"spectral_px": float(lam), "peak_px": peak_wavelength(f, periodic),
                   "local_median_px": float(np.median(local_column_spacing(f, periodic)))}
        if pixel_size_mm is not None:
            spacing["spectral_mm"] = float(lam * pixel_size_mm)
    except ConfigError as err:
        lam, spacing = None, {"spectral_px": None, "reason": str(err)}
    stats["orientation_spacing"] = spacing
    stats["pinwheels"], pw = _pinwheel_stats(f, periodic, lam, pixel_size_mm)
    k, p = radial_spectrum(f, periodic)
    stats["spectrum"] = {"k_rad_per_px": k.tolist(), "power": (p / p.sum()).tolist()}
    stats["selectivity"] = selectivity_statistics(f, pw, periodic, from_angles)
    stats["zones"] = (zone_statistics(f, lam, periodic, pw) if lam is not None
                      else {"linear_zone_fraction": None, "reason": "column spacing undefined"})

    if od is None:
        stats["od"] = {"spacing_px": None, "od_or_wavelength_ratio": None, "reason": "no OD map given"}
        stats["crossing_angles"] = {"mean_deg": None, "reason": "no OD map given"}
        stats["pinwheel_od_position"] = {"ratio_to_chance": None, "reason": "no OD map given"}
    else:
        z = as_real_map(od, periodic=periodic, name="od")
        if z.shape != f.shape:
            raise ConfigError("od", f"shape {z.shape} differs from the orientation map's {f.shape}")
        try:
            lam_od = od_spacing(z, periodic)
            stats["od"] = {"spacing_px": float(lam_od),
                           "local_median_px": float(np.median(local_column_spacing(z, periodic))),
                           "od_or_wavelength_ratio": None if lam is None else float(lam_od / lam)}
            if pixel_size_mm is not None:
                stats["od"]["spacing_mm"] = float(lam_od * pixel_size_mm)
            stats["pinwheel_od_position"] = pinwheel_od_position(pw, z, lam_od, periodic)
        except ConfigError as err:
            stats["od"] = {"spacing_px": None, "od_or_wavelength_ratio": None, "reason": str(err)}
            stats["pinwheel_od_position"] = {"ratio_to_chance": None, "reason": str(err)}
        angles = crossing_angles(f, z, periodic)
        stats["crossing_angles"] = crossing_angle_histogram(angles)

    stats["retinotopy"] = (retinotopy_regularity(*retinotopy) if retinotopy is not None
                           else {"magnification_cv": None, "reason": "no retinotopic map given"})
    return stats


def scalar_stats(stats: dict, prefix: str = "") -> dict:
    """Flatten the scalar entries of an ``analyse_map`` dict to dotted keys (for stats.csv)."""
    out: dict = {}
    for key, val in stats.items():
        name = f"{prefix}{key}"
        if isinstance(val, dict):
            out.update(scalar_stats(val, name + "."))
        elif val is None or isinstance(val, (bool, int, float, str)):
            out[name] = val
    return out
