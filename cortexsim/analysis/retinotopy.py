"""Regularity of the retinotopic map ``(x, y)(r)`` (receptive-field centres).

From the Jacobian ``J = d(x, y)/d(col, row)``: local areal magnification
``M = |det J|`` (visual-field area per cortical pixel), its spread
``CV(M) = std M / mean M`` (0 for a perfectly regular map), the mean
anisotropy ``s_max / s_min`` of J's singular values (1 = conformal), and the
fraction of folded pixels whose ``det J`` has the minority sign (a
topological defect: the map locally mirrors).  Cf. the distortions and folds
of Schulten & Zeller's Fig. 5 and Obermayer et al. 1992.
"""

from __future__ import annotations

import numpy as np

from cortexsim.errors import ConfigError


def retinotopy_regularity(x: np.ndarray, y: np.ndarray) -> dict:
    """Magnification mean / CV, anisotropy and fold fraction of a retinotopic map.

    Uses central differences (:func:`numpy.gradient`): retinotopic
    coordinates are not periodic even on a toroidal cortex.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.shape != y.shape or x.ndim != 2:
        raise ConfigError("retinotopy", f"x and y must be 2-D maps of one shape, got {x.shape}, {y.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ConfigError("retinotopy", "contains NaN/inf values")
    xr, xc = np.gradient(x)
    yr, yc = np.gradient(y)
    det = xc * yr - xr * yc
    if np.all(det == 0):
        raise ConfigError("retinotopy", "map is degenerate (zero magnification everywhere)")
    m = np.abs(det)
    J = np.stack([np.stack([xc, xr], -1), np.stack([yc, yr], -1)], -2)
    s = np.linalg.svd(J, compute_uv=False)
    with np.errstate(divide="ignore"):
        aniso = s[..., 0] / s[..., 1]
    majority = np.sign(np.sum(np.sign(det))) or 1.0
    return {"magnification_mean": float(m.mean()), "magnification_cv": float(m.std() / m.mean()),
            "anisotropy_median": float(np.median(aniso)),
            "fold_fraction": float(np.mean(np.sign(det) == -majority))}
