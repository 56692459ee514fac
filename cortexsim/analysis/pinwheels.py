"""Pinwheels: the point singularities of an orientation map.

A pinwheel is a zero of the complex field ``f = q*exp(2i*phi)``; going once
counter-clockwise around it, ``phi`` turns by ``+pi`` or ``-pi``, its
topological charge is ``+1/2`` or ``-1/2`` (Bonhoeffer & Grinvald 1991;
Obermayer & Blasdel 1993).

Conventions (all functions here): pixel ``(row, col) = (y, x)``; "counter-
clockwise" means positive orientation of the (x, y) frame, x = column
index, y = row index, so ``f = (x - x0) + i(y - y0)`` has charge ``+1/2``.

Two independent detectors are provided and must agree:

* :func:`pinwheels_by_contours` - crossings of the zero contours of Re f
  and Im f (marching squares, :func:`skimage.measure.find_contours`); the
  charge is ``sign(det d(Re f, Im f)/d(x, y)) / 2``.
* :func:`pinwheels_by_winding` - winding number of ``arg f`` around every
  plaquette of four neighbouring pixels; the position is the zero of the
  bilinear interpolant inside the plaquette.
"""

from __future__ import annotations

import numpy as np
from skimage.measure import find_contours

from cortexsim.analysis.fields import as_field

__all__ = [
    "find_pinwheels", "pinwheels_by_contours", "pinwheels_by_winding",
    "plaquette_winding", "pinwheel_density", "match_points",
]


def wrap_padded(f: np.ndarray, periodic: bool) -> np.ndarray:
    """Field with the first row/column repeated at the end when periodic.

    This makes exactly one cell per pixel on the torus, so a pinwheel
    across the wrap edge lies in one cell and is found once.
    """
    return np.pad(f, ((0, 1), (0, 1)), mode="wrap") if periodic else f


def plaquette_winding(field: np.ndarray, periodic: bool = True) -> np.ndarray:
    """Winding number of ``arg(field)`` around each plaquette, in full turns.

    ``w[i, j] = (1/2pi) * sum over the loop (i,j)->(i,j+1)->(i+1,j+1)->(i+1,j)
    of wrap(arg f_b - arg f_a)``, each step wrapped to (-pi, pi].  The loop is
    counter-clockwise in the (x, y) = (col, row) frame.  Shape (H, W) when
    periodic, (H-1, W-1) otherwise.  For an orientation field a winding of
    +-1 is a pinwheel of charge +-1/2.
    """
    fp = wrap_padded(np.asarray(field), periodic)
    c00, c01, c11, c10 = fp[:-1, :-1], fp[:-1, 1:], fp[1:, 1:], fp[1:, :-1]
    # angle(b * conj(a)) is the step of the phase, already wrapped to (-pi, pi].
    total = (np.angle(c01 * np.conj(c00)) + np.angle(c11 * np.conj(c01))
             + np.angle(c10 * np.conj(c11)) + np.angle(c00 * np.conj(c10)))
    return np.rint(total / (2 * np.pi)).astype(int)


def bilinear_zero(c00: complex, c01: complex, c10: complex, c11: complex) -> tuple[float, float]:
    """Zero (a, b) = (row, col offsets) of the bilinear interpolant in a cell.

    ``f(a, b) = A + B b + a (C + D b)`` with A=c00, B=c01-c00, C=c10-c00,
    D=c11-c01-c10+c00.  ``f = 0`` needs ``a = -(A+Bb)/(C+Db)`` real, i.e.
    ``Im[(A+Bb) conj(C+Db)] = 0``, a quadratic in b.  Of its roots we keep
    the one inside (or nearest) the unit cell.
    """
    A, B, C, D = c00, c01 - c00, c10 - c00, c11 - c01 - c10 + c00
    coeffs = [np.imag(B * np.conj(D)), np.imag(A * np.conj(D) + B * np.conj(C)), np.imag(A * np.conj(C))]
    best, best_bad = (0.5, 0.5), np.inf
    roots = np.roots(coeffs) if np.any(np.abs(coeffs) > 0) else []
    for b in roots:
        if abs(np.imag(b)) > 1e-9:
            continue
        b = float(np.real(b))
        den = C + D * b
        if abs(den) == 0:
            continue
        a = float(np.real(-(A + B * b) / den))
        # distance outside the unit square (0 when inside)
        bad = max(0.0, -a, a - 1) + max(0.0, -b, b - 1)
        if bad < best_bad:
            best, best_bad = (a, b), bad
    a, b = best
    return float(np.clip(a, 0, 1)), float(np.clip(b, 0, 1))


def pinwheels_by_winding(field: np.ndarray, periodic: bool = True) -> np.ndarray:
    """Pinwheels from the plaquette winding number (see :func:`plaquette_winding`).

    Returns an array of rows ``(y, x, charge)``; positions are the zero of
    the bilinear interpolant of ``f`` in the plaquette, wrapped into
    ``[0, H) x [0, W)`` when periodic.
    """
    f = as_field(field, periodic=periodic)
    H, W = f.shape
    w = plaquette_winding(f, periodic)
    fp = wrap_padded(f, periodic)
    rows = []
    for i, j in zip(*np.nonzero(w)):
        a, b = bilinear_zero(fp[i, j], fp[i, j + 1], fp[i + 1, j], fp[i + 1, j + 1])
        y, x = i + a, j + b
        if periodic:
            y, x = y % H, x % W
        rows.append((y, x, 0.5 * np.sign(w[i, j])))
    return np.array(rows, dtype=float).reshape(-1, 3)


def _segments(contours: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """All polyline segments (n, 2, 2) of marching-squares contours and their cell."""
    segs = [np.stack([c[:-1], c[1:]], axis=1) for c in contours if len(c) > 1]
    if not segs:
        return np.empty((0, 2, 2)), np.empty((0, 2), dtype=int)
    segs = np.concatenate(segs)
    # marching squares puts every segment inside one cell: its midpoint says which
    cells = np.floor(segs.mean(axis=1)).astype(int)
    return segs, cells


def pinwheels_by_contours(field: np.ndarray, periodic: bool = True) -> np.ndarray:
    """Pinwheels as crossings of the zero contours of Re f and Im f.

    Both contour sets come from marching squares, whose segments are straight
    within one cell, so crossings are found by intersecting the Re- and
    Im-segments that share a cell.  Charge = ``sign(n_Re x n_Im) / 2`` with
    ``n`` the segment normals pointing to positive values, i.e. the sign of
    the Jacobian ``det d(Re f, Im f)/d(x, y)`` of the piecewise-linear field.  Returns rows ``(y, x, charge)``.
    """
    f = as_field(field, periodic=periodic)
    H, W = f.shape
    fp = wrap_padded(f, periodic)
    seg_re, cell_re = _segments(find_contours(fp.real, 0.0))
    seg_im, cell_im = _segments(find_contours(fp.imag, 0.0))
    key_re = cell_re[:, 0] * (W + 2) + cell_re[:, 1]
    key_im = cell_im[:, 0] * (W + 2) + cell_im[:, 1]
    common = np.intersect1d(key_re, key_im)
    # group segments by cell once (sorted keys + searchsorted) instead of masking per cell
    o_re, o_im = np.argsort(key_re, kind="stable"), np.argsort(key_im, kind="stable")
    k_re, k_im = key_re[o_re], key_im[o_im]
    lo_re, hi_re = np.searchsorted(k_re, common, "left"), np.searchsorted(k_re, common, "right")
    lo_im, hi_im = np.searchsorted(k_im, common, "left"), np.searchsorted(k_im, common, "right")
    found: list[tuple[float, float, float]] = []
    for n, key in enumerate(common):
        for s in seg_re[o_re[lo_re[n]:hi_re[n]]]:
            for t in seg_im[o_im[lo_im[n]:hi_im[n]]]:
                p = _intersect(s[0], s[1], t[0], t[1])
                if p is None:
                    continue
                y, x = p
                i, j = int(key // (W + 2)), int(key % (W + 2))
                n_re = _positive_normal(s, fp.real, i, j)
                n_im = _positive_normal(t, fp.imag, i, j)
                # charge = sign of grad(Re f) x grad(Im f) in the (x, y) frame
                det = n_re[0] * n_im[1] - n_re[1] * n_im[0]
                if det == 0:
                    continue
                if periodic:
                    y, x = y % H, x % W
                found.append((y, x, 0.5 * np.sign(det)))
    pts = np.array(found, dtype=float).reshape(-1, 3)
    return _dedupe(pts, (H, W) if periodic else None)


def _positive_normal(seg: np.ndarray, values: np.ndarray, i: int, j: int) -> tuple[float, float]:
    """Normal (x, y) of a marching-squares segment in cell (i, j), pointing to values > 0.

    The segment's first end lies on a cell edge between two corners of
    opposite sign; the normal is oriented toward the positive corner.  This
    is the gradient direction of the piecewise-linear model marching squares
    uses, and is decided locally even in ambiguous (saddle) cells.
    """
    (r0, c0), (r1, c1) = seg
    nx, ny = (r1 - r0), -(c1 - c0)  # tangent (x, y) = (dc, dr) rotated by -90 deg
    if abs(r0 - round(r0)) < abs(c0 - round(c0)):  # on a horizontal edge (row fixed)
        re = int(round(r0))
        corner = (re, j) if values[re, j] > 0 else (re, j + 1)
    else:  # on a vertical edge (column fixed)
        ce = int(round(c0))
        corner = (i, ce) if values[i, ce] > 0 else (i + 1, ce)
    ex, ey = corner[1] - c0, corner[0] - r0
    return (nx, ny) if nx * ex + ny * ey > 0 else (-nx, -ny)


def _intersect(p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, p4: np.ndarray):
    """Intersection of segments p1p2 and p3p4 (closed), or None."""
    d1, d2 = p2 - p1, p4 - p3
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if den == 0:
        return None
    r = p3 - p1
    t = (r[0] * d2[1] - r[1] * d2[0]) / den
    u = (r[0] * d1[1] - r[1] * d1[0]) / den
    eps = 1e-9
    if -eps <= t <= 1 + eps and -eps <= u <= 1 + eps:
        return p1 + t * d1
    return None


def _dedupe(pts: np.ndarray, period: tuple[int, int] | None, tol: float = 1e-6) -> np.ndarray:
    """Drop repeated crossings (a crossing exactly on a cell edge is seen from both cells)."""
    from scipy.spatial import cKDTree

    if len(pts) < 2:
        return pts
    box = None if period is None else np.asarray(period, dtype=float)
    xy = pts[:, :2] if box is None else np.mod(pts[:, :2], box) % box
    drop = set()
    for i, j in sorted(cKDTree(xy, boxsize=box).query_pairs(tol)):
        if i not in drop and pts[i, 2] == pts[j, 2]:
            drop.add(j)
    return np.delete(pts, sorted(drop), axis=0)


def _dist(p: np.ndarray, q: np.ndarray, period: tuple[int, int] | None) -> float:
    d = np.abs(np.asarray(p) - np.asarray(q))
    if period is not None:
        d = np.minimum(d, np.asarray(period) - d)
    return float(np.hypot(*d))


def find_pinwheels(field: np.ndarray, periodic: bool = True, method: str = "contours") -> np.ndarray:
    """Pinwheel positions and charges of an orientation map.

    Parameters
    ----------
    field:
        Complex ``q*exp(2i*phi)`` (H, W), or real angles ``phi`` in radians.
    periodic:
        Treat the map as a torus (a pinwheel across the wrap edge is found once).
    method:
        ``"contours"`` (zero-contour crossings, default) or ``"winding"``.

    Returns
    -------
    Float array of rows ``(y, x, charge)`` in pixel units, charge = +-0.5,
    sorted by (y, x).
    """
    if method == "contours":
        pts = pinwheels_by_contours(field, periodic)
    elif method == "winding":
        pts = pinwheels_by_winding(field, periodic)
    else:
        raise ValueError(f"method must be 'contours' or 'winding', got {method!r}")
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    return pts[order]


def match_points(a: np.ndarray, b: np.ndarray, shape: tuple[int, int] | None = None,
                 max_dist: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """One-to-one match of point sets ``a`` and ``b`` (rows y, x, ...).

    Minimises the summed distance over pairs closer than ``max_dist``
    (:func:`scipy.optimize.linear_sum_assignment`), so two pinwheels close
    together are not both matched to the same partner.  ``shape`` gives the
    torus periods for periodic distances.  Returns, for each row of ``a``,
    the index of its partner in ``b`` (-1: none) and the distance (inf: none).
    """
    from scipy.optimize import linear_sum_assignment
    from scipy.spatial import cKDTree

    idx, dist = np.full(len(a), -1), np.full(len(a), np.inf)
    if len(a) == 0 or len(b) == 0:
        return idx, dist
    box = None if shape is None else np.asarray(shape, dtype=float)
    pa = a[:, :2] if box is None else np.mod(a[:, :2], box) % box
    pb = b[:, :2] if box is None else np.mod(b[:, :2], box) % box
    ta, tb = cKDTree(pa, boxsize=box), cKDTree(pb, boxsize=box)
    sparse = ta.sparse_distance_matrix(tb, max_dist, output_type="coo_matrix")
    big = 1e6
    cost = np.full((len(a), len(b)), big)
    cost[sparse.row, sparse.col] = sparse.data
    rows, cols = linear_sum_assignment(cost)
    ok = cost[rows, cols] < big
    idx[rows[ok]], dist[rows[ok]] = cols[ok], cost[rows[ok], cols[ok]]
    return idx, dist


def pinwheel_density(field: np.ndarray, periodic: bool = True, spacing: float | None = None) -> float:
    """Pinwheel density per hypercolumn area, ``rho = n / (A / Lambda^2)``.

    ``n`` = number of pinwheels, ``A`` = analysed area in px^2 (H*W on the
    torus, (H-1)(W-1) cells otherwise), ``Lambda`` = column spacing from the
    power spectrum (:func:`cortexsim.analysis.column_spacing`) unless given.
    Kaschube et al. (2010, Science 330:1113) measured rho ~ pi in tree shrew,
    galago, cat and ferret.
    """
    from cortexsim.analysis.spacing import column_spacing

    f = as_field(field, periodic=periodic)
    H, W = f.shape
    lam = column_spacing(f, periodic=periodic) if spacing is None else float(spacing)
    n = len(find_pinwheels(f, periodic=periodic))
    area = H * W if periodic else (H - 1) * (W - 1)
    return float(n * lam ** 2 / area)
