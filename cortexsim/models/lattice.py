"""The SOM sheet's lattice in numpy: unit positions, lattice distances, neighbours.

Unit j = (r, c) (row-major, j = r W + c) sits at

    rectangular:  (x, y) = (c, r)
    hexagonal:    (x, y) = (c + (r mod 2) / 2, r sqrt(3) / 2)

(odd rows shifted half a unit: every unit has six neighbours at distance 1).
The lattice distance ||j - s|| of Schulten & Zeller eq. [9] is the Euclidean
distance between positions; on a torus the minimum image over the periods
W along x and H (rows) along y.  A hexagonal torus needs an even number of
rows, so that the shifted rows alternate across the seam too.

The Taichi kernels (:mod:`cortexsim.kernels.som_variants`,
:mod:`cortexsim.kernels.som_batch`) compute the same distances per unit; the
tests compare them with this module, which the inspection tools
(:mod:`.som_inspect`) and the plots use.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError

LATTICES = ("rectangular", "hexagonal")
ROW_PITCH = {"rectangular": 1.0, "hexagonal": float(np.sqrt(3.0) / 2.0)}


def check_lattice(lattice: str, shape: tuple[int, int], torus: bool) -> str:
    """``lattice`` if it is known and fits the sheet (ConfigError otherwise)."""
    if lattice not in LATTICES:
        raise ConfigError("lattice", f"must be one of {', '.join(LATTICES)}, got {lattice!r}")
    if lattice == "hexagonal" and torus and shape[0] % 2:
        raise ConfigError("lattice", f"a hexagonal torus needs an even number of rows, got shape "
                                     f"{tuple(shape)} (use an even height or topology='plane')")
    return lattice


def unit_positions(shape: tuple[int, int], lattice: str = "rectangular") -> np.ndarray:
    """(H * W, 2) positions (x, y) of the units in the plane (row-major order)."""
    h, w = shape
    r, c = np.divmod(np.arange(h * w), w)
    x = c.astype(np.float64)
    if lattice == "hexagonal":
        x = x + 0.5 * (r % 2)
    return np.stack([x, r * ROW_PITCH[lattice]], axis=1)


def lattice_sq_distance(shape: tuple[int, int], lattice: str, torus: bool,
                        a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """||a - b||^2 on the lattice for unit indices a, b (broadcast), minimum image on a torus."""
    h, w = shape
    ra, ca = np.divmod(np.asarray(a), w)
    rb, cb = np.divmod(np.asarray(b), w)
    dy = (ra - rb).astype(np.float64)
    dx = (ca - cb).astype(np.float64)
    if lattice == "hexagonal":
        dx = dx + 0.5 * ((ra % 2) - (rb % 2))
    if torus:
        dx = dx - w * np.round(dx / w)
        dy = dy - h * np.round(dy / h)
    return dx * dx + (ROW_PITCH[lattice] * dy) ** 2


def are_adjacent(shape: tuple[int, int], lattice: str, torus: bool,
                 a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether units a and b are lattice neighbours (or the same unit).

    Rectangular: the 8-neighbourhood (max(|dx|, |dy|) <= 1, as the topographic
    error of Kiviluoto 1996 is usually taken); hexagonal: the 6 units at
    distance 1.
    """
    if lattice == "hexagonal":
        return lattice_sq_distance(shape, lattice, torus, a, b) <= 1.0 + 1e-9
    h, w = shape
    ra, ca = np.divmod(np.asarray(a), w)
    rb, cb = np.divmod(np.asarray(b), w)
    dy, dx = np.abs(ra - rb), np.abs(ca - cb)
    if torus:
        dy, dx = np.minimum(dy, h - dy), np.minimum(dx, w - dx)
    return np.maximum(dx, dy) <= 1


def neighbour_table(shape: tuple[int, int], lattice: str, torus: bool) -> np.ndarray:
    """(N, 8) indices of each unit's lattice neighbours (:func:`are_adjacent`, itself
    excluded), padded with -1 (edges of a plane, small tori)."""
    h, w = shape
    n = h * w
    out = np.full((n, 8), -1, np.int64)
    offsets = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
    r, c = np.divmod(np.arange(n), w)
    for j in range(n):
        found: list[int] = []
        for dr, dc in offsets:
            rr, cc = r[j] + dr, c[j] + dc
            if torus:
                rr, cc = rr % h, cc % w
            elif not (0 <= rr < h and 0 <= cc < w):
                continue
            k = int(rr * w + cc)
            if k != j and k not in found and are_adjacent(shape, lattice, torus, j, k):
                found.append(k)
        out[j, :len(found)] = found
    return out
