"""Detection of the inverted hierarchy: sub-maps at fixed phi_n that each fill (x, y).

When the spread of the columnar feature phi exceeds the extent of the (x, y)
domain, the roles swap (Schulten & Zeller, "Development of Maps in the Visual Cortex";
Obermayer, Blasdel & Schulten 1992): phi becomes the slowly varying,
"primary" variable and the map splits into patches r -> (x, y, phi_n), n = 1,
2, ..., each with phi ~ phi_n fixed and covering the whole (x, y) domain.

Algorithm (:func:`find_submaps`):

1. levels phi_n: peaks of a Gaussian kernel density of the units' phi values
   (bandwidth ``bandwidth`` times the range), each unit assigned to the
   nearest level;
2. sub-maps: connected sheet regions of one level (4-connectivity, joined
   across a torus's edges) with at least ``min_units`` units;
3. a sub-map *fills* (x, y) when its units' (x, y) fall into at least
   ``min_coverage`` of the cells of a ``grid`` x ``grid`` partition of the domain.
   and it is a *block*, not a network of thin columns: its largest inscribed disc
   has radius >= ``compactness`` * sqrt(size).  A column of the normal hierarchy is
   a connected region too and, meandering over the whole retinotopic map, may touch
   every part of (x, y); but it is only a column's width thick, so it does not count.  Optionally
   (``min_cover`` > 0) its in-plane map must also cover the domain in the oriented
   sense, |sum of det d(x, y)/d(col, row) over its plaquettes| / (Lx Ly) >=
   ``min_cover`` (1 for a clean retinotopic map); off by default, because learned
   sub-maps carry defects (singular points, folds) that cancel part of that area.

For a periodic retina on a torus sheet the total oriented area over the whole
sheet is an integer, the number of times the sheet wraps the retina, so a map
split into n sub-maps has a cover of about n.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.signal import find_peaks

from .order_parameters import label_regions, jacobian_determinant


@dataclass(frozen=True)
class SubMaps:
    """``count`` sub-maps that fill (x, y); ``levels`` phi_n (one per density peak);
    ``labels`` (H, W) sub-map index per unit (-1: in no sub-map); per sub-map its
    ``level`` index, ``size`` (units), ``cover`` (oriented area / domain area),
    grid ``coverage`` of the (x, y) domain and ``inradius`` (lattice units);
    ``total_cover`` of the whole sheet."""

    count: int
    levels: np.ndarray
    labels: np.ndarray
    level_of: np.ndarray
    size: np.ndarray
    cover: np.ndarray
    coverage: np.ndarray
    inradius: np.ndarray
    total_cover: float


def phi_levels(phi: np.ndarray, bandwidth: float = 0.04, prominence: float = 0.1) -> np.ndarray:
    """Peaks of the kernel density of ``phi`` (relative ``prominence`` of the highest peak)."""
    v = np.asarray(phi, np.float64).ravel()
    lo, hi = v.min(), v.max()
    if hi - lo <= 0:
        return np.array([lo])
    grid = np.linspace(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo), 512)
    bw = bandwidth * (hi - lo)
    dens = np.exp(-0.5 * ((grid[:, None] - v[None, :]) / bw) ** 2).sum(axis=1)
    peaks, _ = find_peaks(np.concatenate([[0.0], dens, [0.0]]), prominence=prominence * dens.max())
    return grid[peaks - 1]


def coverage(xy: np.ndarray, extent: tuple[float, float], grid: int = 6) -> float:
    """Fraction of the ``grid`` x ``grid`` cells of [0, Lx) x [0, Ly) that hold a point of ``xy`` (n, 2)."""
    lx, ly = extent
    ix = np.clip((np.mod(xy[:, 0], lx) / lx * grid).astype(int), 0, grid - 1)
    iy = np.clip((np.mod(xy[:, 1], ly) / ly * grid).astype(int), 0, grid - 1)
    return len(set(zip(ix.tolist(), iy.tolist()))) / grid ** 2


def inradius(mask: np.ndarray, torus: bool = True) -> float:
    """Radius of the largest disc inside ``mask`` (distance to the nearest unit outside)."""
    if mask.all():
        return float(max(mask.shape))
    if torus:  # tile 3x3 so that distances run across the edges
        h, w = mask.shape
        return float(ndimage.distance_transform_edt(np.tile(mask, (3, 3)))[h:2 * h, w:2 * w].max())
    return float(ndimage.distance_transform_edt(np.pad(mask, 1))[1:-1, 1:-1].max())


def find_submaps(weights: np.ndarray, extent: tuple[float, float], component: int = -1, torus: bool = True,
                 periodic: bool = True, phi: np.ndarray | None = None, bandwidth: float = 0.04,
                 min_units: int = 8, grid: int = 6, min_cover: float = 0.0,
                 min_coverage: float = 0.8, compactness: float = 0.25) -> SubMaps:
    """Sub-maps of (H, W, D) ``weights`` at fixed levels of ``weights[..., component]``
    (or of a given (H, W) ``phi``, e.g. the orientation angle)."""
    w = np.asarray(weights, np.float64)
    phi = w[..., component] if phi is None else np.asarray(phi, np.float64)
    periods = (float(extent[0]), float(extent[1])) if periodic else (None, None)
    det = jacobian_determinant(w, periods, torus)
    if not torus:  # plaquette (i, j) spans units (i..i+1, j..j+1); give it to unit (i, j)
        det = np.pad(det, ((0, 1), (0, 1)))
    area = float(extent[0]) * float(extent[1])
    levels = phi_levels(phi, bandwidth)
    nearest = np.argmin(np.abs(phi[..., None] - levels[None, None, :]), axis=-1)
    labels = -np.ones(phi.shape, int)
    level_of, sizes, covs, covers, radii = [], [], [], [], []
    for n in range(len(levels)):
        lab, m = label_regions(nearest == n, torus)
        for c in range(1, m + 1):
            mask = lab == c
            if mask.sum() < min_units:
                continue
            labels[mask] = len(sizes)
            level_of.append(n)
            sizes.append(int(mask.sum()))
            covs.append(coverage(w[mask][:, :2], extent, grid))
            covers.append(abs(float(det[mask].sum())) / area)
            radii.append(inradius(mask, torus))
    covs_a, covers_a, radii_a = np.array(covs), np.array(covers), np.array(radii)
    sizes_a = np.array(sizes, int)
    fills = ((covs_a >= min_coverage) & (covers_a >= min_cover)
             & (radii_a >= compactness * np.sqrt(sizes_a))) if covs else np.zeros(0, bool)
    return SubMaps(int(fills.sum()), levels, labels, np.array(level_of, int), sizes_a,
                   covers_a, covs_a, radii_a, abs(float(det.sum())) / area)
