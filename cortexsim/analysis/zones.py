"""Linear zones, fractures, saddle points and extrema of an orientation map.

Fig. 4 of Schulten & Zeller (after Blasdel 1992; Obermayer & Blasdel 1993)
marks four kinds of places; we define them from the orientation gradient
``g = grad phi`` (rad/px, :func:`~cortexsim.analysis.gradients.orientation_gradient`)
and the column spacing ``Lambda``.  The reference rate ``g_lin = pi / Lambda``
is that of a linear zone: phi runs through its 180 deg once per Lambda.

* **Linear zone**: pixel where ``g`` points the same way throughout its
  neighbourhood and its magnitude is moderate:
  ``C = |G_s * g_c| / (G_s * |g_c|) >= 0.8`` (vector coherence in a Gaussian
  window of ``s = Lambda/8``; ``g_c`` = ``g`` with magnitude clipped at
  ``3 g_lin`` so pinwheel singularities do not dominate the window) and
  ``g_lin/4 <= |g| <= 3 g_lin``.  Macaque: ~50% of the area (Obermayer &
  Blasdel 1993).  A band-pass Gaussian random map (ring width 10%) gives
  ~40% with these thresholds; a linear ramp gives 100%.
* **Fracture**: pixel with ``|g| > 3 g_lin`` (orientation changes by more
  than 3x the linear-zone rate) farther than ``Lambda/8`` from every
  pinwheel.  At a charge-1/2 pinwheel ``|g| = 1/(2r)``, which exceeds
  ``3 g_lin`` only within ``r < Lambda/(6 pi) ~ 0.05 Lambda``, so the
  exclusion removes pinwheel cores and nothing else.  Fractures are counted
  as 8-connected components.
* **Saddle point / extremum**: a zero of the vector field ``g`` that is not a
  pinwheel (farther than ``Lambda/8`` from one): index -1 (``det Hess phi <
  0``) is a saddle point of phi, index +1 an extremum (local max or min of
  orientation).  Zeros are found by the plaquette winding of ``g_x + i g_y``.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from cortexsim.analysis.fields import as_field
from cortexsim.analysis.gradients import orientation_gradient
from cortexsim.analysis.pinwheels import bilinear_zero, wrap_padded, find_pinwheels, plaquette_winding

COHERENCE_MIN = 0.8
COHERENCE_WINDOW = 1.0 / 8.0  # Gaussian sigma in units of Lambda
FRACTURE_FACTOR = 3.0
FLAT_FACTOR = 0.25
PINWHEEL_EXCLUSION = 1.0 / 8.0


def _distance_to_points(shape: tuple[int, int], points: np.ndarray, periodic: bool) -> np.ndarray:
    """Distance (px) from every pixel to the nearest of ``points`` (rows y, x)."""
    from scipy.spatial import cKDTree

    H, W = shape
    if len(points) == 0:
        return np.full(shape, np.inf)
    yy, xx = np.mgrid[0:H, 0:W]
    grid = np.stack([yy.ravel(), xx.ravel()], axis=1).astype(float)
    box = np.array([H, W], float) if periodic else None
    pts = np.mod(points[:, :2], box) % box if periodic else points[:, :2]
    d, _ = cKDTree(pts, boxsize=box).query(grid)
    return d.reshape(shape)


def zone_masks(field: np.ndarray, spacing: float, periodic: bool = True,
               pinwheels: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Masks ``linear``, ``fracture`` and the maps ``gradient`` (|g|), ``coherence`` (see module doc)."""
    f = as_field(field, periodic=periodic)
    pw = find_pinwheels(f, periodic) if pinwheels is None else pinwheels
    gx, gy = orientation_gradient(f, periodic)
    g = np.hypot(gx, gy)
    g_lin = np.pi / spacing
    g_fin = np.where(np.isfinite(g), g, np.inf)
    clip = np.minimum(1.0, FRACTURE_FACTOR * g_lin / np.maximum(g_fin, 1e-300))
    cx, cy = np.nan_to_num(gx * clip), np.nan_to_num(gy * clip)
    mode = "wrap" if periodic else "reflect"
    s = COHERENCE_WINDOW * spacing
    num = np.hypot(ndimage.gaussian_filter(cx, s, mode=mode), ndimage.gaussian_filter(cy, s, mode=mode))
    den = ndimage.gaussian_filter(np.hypot(cx, cy), s, mode=mode)
    coherence = np.where(den > 0, num / np.maximum(den, 1e-300), 0.0)
    near_pw = _distance_to_points(f.shape, pw, periodic) <= PINWHEEL_EXCLUSION * spacing
    linear = (coherence >= COHERENCE_MIN) & (g_fin >= FLAT_FACTOR * g_lin) & (g_fin <= FRACTURE_FACTOR * g_lin)
    fracture = (g_fin > FRACTURE_FACTOR * g_lin) & ~near_pw
    return {"linear": linear, "fracture": fracture, "gradient": g, "coherence": coherence, "near_pinwheel": near_pw}


def orientation_critical_points(field: np.ndarray, spacing: float, periodic: bool = True,
                                pinwheels: np.ndarray | None = None) -> np.ndarray:
    """Zeros of ``grad phi`` away from pinwheels: rows ``(y, x, index)``, index -1 saddle, +1 extremum."""
    f = as_field(field, periodic=periodic)
    H, W = f.shape
    pw = find_pinwheels(f, periodic) if pinwheels is None else pinwheels
    gx, gy = orientation_gradient(f, periodic)
    g = gx + 1j * gy
    bad = ~np.isfinite(g) | (_distance_to_points(f.shape, pw, periodic) <= PINWHEEL_EXCLUSION * spacing)
    g = np.where(bad, 0, g)
    w = plaquette_winding(g, periodic)
    bp = wrap_padded(bad, periodic)
    cell_bad = bp[:-1, :-1] | bp[:-1, 1:] | bp[1:, :-1] | bp[1:, 1:]
    w[cell_bad] = 0
    gp = wrap_padded(g, periodic)
    rows = []
    for i, j in zip(*np.nonzero(w)):
        a, b = bilinear_zero(gp[i, j], gp[i, j + 1], gp[i + 1, j], gp[i + 1, j + 1])
        y, x = i + a, j + b
        if periodic:
            y, x = y % H, x % W
        rows.append((y, x, float(np.sign(w[i, j]))))
    return np.array(rows, dtype=float).reshape(-1, 3)


def zone_statistics(field: np.ndarray, spacing: float, periodic: bool = True,
                    pinwheels: np.ndarray | None = None) -> dict:
    """Area fractions of linear zones and fractures, fracture count, saddle / extremum counts."""
    f = as_field(field, periodic=periodic)
    pw = find_pinwheels(f, periodic) if pinwheels is None else pinwheels
    masks = zone_masks(f, spacing, periodic, pw)
    labels, n_fractures = ndimage.label(masks["fracture"], structure=np.ones((3, 3)))
    crit = orientation_critical_points(f, spacing, periodic, pw)
    hypercolumns = f.size / spacing ** 2
    return {
        "linear_zone_fraction": float(masks["linear"].mean()),
        "fracture_fraction": float(masks["fracture"].mean()),
        "n_fractures": int(n_fractures),
        "n_saddle_points": int(np.sum(crit[:, 2] < 0)),
        "n_extrema": int(np.sum(crit[:, 2] > 0)),
        "saddle_points_per_hypercolumn": float(np.sum(crit[:, 2] < 0) / hypercolumns),
        "saddle_points": crit[crit[:, 2] < 0, :2].tolist(),
    }
