"""Iso-orientation lines, OD borders, and how they cross.

* Iso-orientation line at angle theta: the set ``phi = theta``, found as the
  zero contour of ``sin 2(phi - theta) = Im(e^{2i(phi - theta)})`` on the
  branch ``cos 2(phi - theta) > 0`` (the other branch is theta + 90 deg).
  Fig. 4 (right) of Schulten & Zeller draws them every 11.25 deg.
* OD border: the zero contour of the (mean-free) ocular dominance ``z``.
* Crossing angle at an OD-border point: the acute angle between the
  iso-orientation line and the border there.  The iso-orientation line is
  normal to ``grad phi`` and the border normal to ``grad z``, so
  ``alpha = arccos(|grad phi . grad z| / (|grad phi| |grad z|))`` in
  [0, 90] deg.  Macaque: concentrated near 90 deg (Obermayer & Blasdel 1993,
  J Neurosci 13:4114; Bartfeld & Grinvald 1992).
* Pinwheel-to-OD-border distance, normalised by ``Lambda_OD / 4`` (the
  distance from a border to the centre of an OD band of period Lambda_OD):
  0 = on a border, ~1 = at a band centre.  Macaque pinwheels lie near OD
  column centres (Bartfeld & Grinvald 1992; Obermayer & Blasdel 1993).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from skimage.measure import find_contours

from cortexsim.analysis.fields import as_field, as_real_map, orientation
from cortexsim.analysis.gradients import derivatives, orientation_gradient, sample

#: Bin edges (deg) of the crossing-angle histogram.
CROSSING_BINS_DEG = np.arange(0.0, 90.0 + 1e-9, 10.0)


def iso_orientation_contours(phi_or_field: np.ndarray, step_deg: float = 11.25) -> list[tuple[float, list[np.ndarray]]]:
    """Iso-orientation lines every ``step_deg`` deg: list of (theta_rad, [polylines (n, 2) row, col])."""
    arr = np.asarray(phi_or_field)
    phi = orientation(arr) if np.iscomplexobj(arr) else np.mod(arr.astype(float), np.pi)
    out = []
    for theta in np.deg2rad(np.arange(0.0, 180.0 - 1e-9, step_deg)):
        s, c = np.sin(2 * (phi - theta)), np.cos(2 * (phi - theta))
        out.append((float(theta), find_contours(s, 0.0, mask=c > 0)))
    return out


def od_borders(od: np.ndarray) -> list[np.ndarray]:
    """OD borders: polylines (n, 2) (row, col) of the zero contour of ``z - mean(z)``."""
    z = np.asarray(od, dtype=float)
    return find_contours(z - z.mean(), 0.0)


def _densify(lines: list[np.ndarray], step: float = 0.25) -> np.ndarray:
    """Points along polylines at most ``step`` px apart (for nearest-border distances)."""
    pts = []
    for line in lines:
        for a, b in zip(line[:-1], line[1:]):
            n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
            t = np.arange(n)[:, None] / n
            pts.append(a + t * (b - a))
        pts.append(line[-1:])
    return np.concatenate(pts) if pts else np.empty((0, 2))


def crossing_angles(field: np.ndarray, od: np.ndarray, periodic: bool = True) -> np.ndarray:
    """Acute crossing angles (deg) between iso-orientation lines and OD borders.

    Evaluated at every vertex of the OD-border contour (marching squares),
    from bilinearly sampled gradients of phi and z; points where either
    gradient is zero or undefined (a pinwheel) are left out.
    """
    f = as_field(field, periodic=periodic)
    z = as_real_map(od, periodic=periodic)
    if z.shape != f.shape:
        raise ValueError(f"od shape {z.shape} differs from the orientation map's {f.shape}")
    gx, gy = orientation_gradient(f, periodic)
    zx, zy = derivatives(z, periodic)
    lines = od_borders(z)
    pts = np.concatenate(lines) if lines else np.empty((0, 2))
    if len(pts) == 0:
        return np.empty(0)
    if periodic:
        pts = np.mod(pts, f.shape)
    # grad phi is infinite at pinwheels: zero it there for interpolation and drop
    # the border points whose interpolation stencil touched such a pixel
    good = np.isfinite(gx) & np.isfinite(gy)
    gxs, gys = sample(np.where(good, gx, 0), pts, periodic), sample(np.where(good, gy, 0), pts, periodic)
    zxs, zys = sample(zx, pts, periodic), sample(zy, pts, periodic)
    near_bad = sample((~good).astype(float), pts, periodic) > 0
    norm = np.hypot(gxs, gys) * np.hypot(zxs, zys)
    ok = (norm > 1e-12) & ~near_bad
    cosang = np.abs(gxs * zxs + gys * zys)[ok] / norm[ok]
    return np.degrees(np.arccos(np.clip(cosang, 0, 1)))


def crossing_angle_histogram(angles_deg: np.ndarray) -> dict:
    """Fraction of border points per 10-deg bin, plus mean / median and fraction > 60 deg.

    For independent, isotropic orientation and OD gradients the angle is
    uniform on [0, 90] deg (mean 45 deg, fraction above 60 deg = 1/3).
    """
    a = np.asarray(angles_deg, dtype=float)
    if a.size == 0:
        return {"bins_deg": CROSSING_BINS_DEG.tolist(), "fraction": None, "mean_deg": None,
                "median_deg": None, "fraction_above_60deg": None, "n_points": 0,
                "reason": "no OD-border points with defined gradients"}
    hist, _ = np.histogram(a, bins=CROSSING_BINS_DEG)
    return {"bins_deg": CROSSING_BINS_DEG.tolist(), "fraction": (hist / a.size).tolist(),
            "mean_deg": float(a.mean()), "median_deg": float(np.median(a)),
            "fraction_above_60deg": float(np.mean(a > 60.0)), "n_points": int(a.size)}


def distance_to_od_border(points: np.ndarray, od: np.ndarray, periodic: bool = True) -> np.ndarray:
    """Euclidean distance (px) from each (row, col) point to the nearest OD border."""
    z = as_real_map(od, periodic=periodic)
    border = _densify(od_borders(z))
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(border) == 0 or len(pts) == 0:
        return np.full(len(pts), np.nan)
    if periodic:
        box = np.asarray(z.shape, dtype=float)
        tree = cKDTree(np.mod(border, box) % box, boxsize=box)
        d, _ = tree.query(np.mod(pts, box) % box)
    else:
        d, _ = cKDTree(border).query(pts)
    return d


def pinwheel_od_position(pinwheels: np.ndarray, od: np.ndarray, od_spacing: float, periodic: bool = True) -> dict:
    """Where pinwheels sit in the OD pattern: distance to nearest border / (Lambda_OD/4).

    Returns the normalised distances of the pinwheels, their mean, the same
    mean over all pixels (what random placement would give), and their ratio
    (> 1: pinwheels sit nearer OD centres than chance).
    """
    z = as_real_map(od, periodic=periodic)
    scale = od_spacing / 4.0
    d_pw = distance_to_od_border(np.asarray(pinwheels)[:, :2], z, periodic) / scale
    rows, cols = np.mgrid[0:z.shape[0], 0:z.shape[1]]
    d_all = distance_to_od_border(np.stack([rows.ravel(), cols.ravel()], axis=1), z, periodic) / scale
    if d_pw.size == 0:
        return {"normalised_distance": [], "mean": None, "mean_all_pixels": float(np.mean(d_all)),
                "ratio_to_chance": None, "reason": "no pinwheels"}
    return {"normalised_distance": d_pw.tolist(), "mean": float(d_pw.mean()),
            "mean_all_pixels": float(np.mean(d_all)),
            "ratio_to_chance": float(d_pw.mean() / np.mean(d_all))}
