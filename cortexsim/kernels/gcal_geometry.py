"""The sheets and connection fields of GCAL (Stevens, Law, Antolík & Bednar 2013), in numpy.

Every sheet is a square of side L centred on the origin of sheet coordinates
(Topographica's convention): with n = round(L d) units per side, unit i has
its centre at x_i = -L/2 + (i + 1/2) L/n.  The sheets nest so that no
connection field the model uses is ever cut by a sheet's edge:

    V1      side L_V1 = area
    LGN     radius L_V1/2 + r_aff + r_gc      (V1's afferent fields and the LGN's gain control)
    retina  radius R_LGN + r_lgn              (the LGN's centre-surround fields)

A connection field (CF) of radius r on a sheet of density d is the list of
integer offsets (dy, dx) with (dy^2 + dx^2) <= (r d)^2 around the unit
nearest the field's centre (Topographica's disk mask on the CF slice).  Only
the offsets inside the disk are stored, so a kernel loops over them with no
mask.  The lateral fields of V1 are centred on the unit itself and lose the
offsets that fall outside the sheet (:func:`lateral_inside`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


#: Topographica's GCAL radii (sheet units): the LGN's centre-surround and gain-control fields,
#: V1's afferent, lateral excitatory and lateral inhibitory fields.
LGN_RADIUS, GC_RADIUS, AFF_RADIUS, EXC_RADIUS, INH_RADIUS = 0.375, 0.25, 0.27083, 0.104, 0.22917


@dataclass(frozen=True)
class Disk:
    """A disk of integer offsets: ``dy``, ``dx`` (int32, same length), ``radius_units``."""

    dy: np.ndarray
    dx: np.ndarray
    radius_units: float

    @property
    def size(self) -> int:
        return int(self.dy.size)

    def distance2(self, density: float) -> np.ndarray:
        """Squared distances of the offsets in sheet coordinates."""
        return (self.dy.astype(np.float64) ** 2 + self.dx.astype(np.float64) ** 2) / density ** 2


def disk_offsets(radius: float, density: float) -> Disk:
    """The offsets within ``radius`` (sheet coordinates) on a sheet of ``density`` units per unit length."""
    ru = radius * density
    h = int(math.floor(ru + 1e-9))
    dy, dx = np.mgrid[-h:h + 1, -h:h + 1]
    keep = dy ** 2 + dx ** 2 <= ru ** 2 + 1e-9
    return Disk(dy[keep].astype(np.int32), dx[keep].astype(np.int32), ru)


def gaussian_on(disk: Disk, density: float, sigma: float) -> np.ndarray:
    """exp(-d^2 / 2 sigma^2) on a disk's offsets, divided by its sum (Topographica's DivisiveNormalizeL1)."""
    g = np.exp(-disk.distance2(density) / (2.0 * sigma ** 2))
    return g / g.sum()


def unit_centres(side: float, n: int) -> np.ndarray:
    """Centres x_i = -side/2 + (i + 1/2) side / n of a sheet's n units along one axis."""
    return -side / 2 + (np.arange(n) + 0.5) * side / n


def nearest_index(x: np.ndarray, side: float, n: int) -> np.ndarray:
    """The index of the unit, on a sheet of ``n`` units over ``side``, whose cell holds each x."""
    idx = np.floor((x + side / 2) * n / side).astype(np.int64)
    return np.clip(idx, 0, n - 1).astype(np.int32)


@dataclass(frozen=True)
class GCALGeometry:
    """Sheet sizes, index maps and CF offsets for one choice of densities and radii.

    All lengths in sheet coordinates (V1's side is ``area``); densities in
    units per unit length.  Build with :func:`make_geometry`.
    """

    area: float
    v1_density: float
    lgn_density: float
    retina_density: float
    n_v1: int
    n_lgn: int
    n_retina: int
    lgn_side: float
    retina_side: float
    lgn_to_retina: np.ndarray   # (n_lgn,) retina index under each LGN row/column centre
    v1_to_lgn: np.ndarray       # (n_v1,) LGN index under each V1 row/column centre
    lgn_field: Disk             # the LGN's centre-surround field, on the retina
    gc_field: Disk              # the LGN's gain-control field, on the LGN
    aff_field: Disk             # V1's afferent field, on the LGN
    exc_field: Disk             # V1's lateral excitatory field, on V1
    inh_field: Disk             # V1's lateral inhibitory field, on V1

    @property
    def v1_centres(self) -> np.ndarray:
        return unit_centres(self.area, self.n_v1)

    @property
    def retina_centres(self) -> np.ndarray:
        return unit_centres(self.retina_side, self.n_retina)

    def key(self) -> tuple:
        """A hashable summary (for the kernel cache)."""
        return (self.n_v1, self.n_lgn, self.n_retina, self.lgn_field.size, self.gc_field.size,
                self.aff_field.size, self.exc_field.size, self.inh_field.size,
                self.lgn_to_retina.tobytes(), self.v1_to_lgn.tobytes(),
                *(f.dy.tobytes() + f.dx.tobytes() for f in
                  (self.lgn_field, self.gc_field, self.aff_field, self.exc_field, self.inh_field)))


def make_geometry(area: float = 1.0, v1_density: float = 48.0, lgn_density: float = 24.0,
                  retina_density: float = 24.0, lgn_radius: float = LGN_RADIUS, gc_radius: float = GC_RADIUS,
                  aff_radius: float = AFF_RADIUS, exc_radius: float = EXC_RADIUS,
                  inh_radius: float = INH_RADIUS) -> GCALGeometry:
    """The nested sheets of the module docstring (defaults: Topographica's GCAL radii)."""
    n_v1 = max(1, int(round(area * v1_density)))
    lgn_side = area + 2 * (aff_radius + gc_radius)
    n_lgn = max(1, int(round(lgn_side * lgn_density)))
    retina_side = lgn_side + 2 * lgn_radius
    n_retina = max(1, int(round(retina_side * retina_density)))
    lgn_to_retina = nearest_index(unit_centres(lgn_side, n_lgn), retina_side, n_retina)
    v1_to_lgn = nearest_index(unit_centres(area, n_v1), lgn_side, n_lgn)
    lgn_field = disk_offsets(lgn_radius, retina_density)
    aff_field = disk_offsets(aff_radius, lgn_density)
    # the margins above keep every field inside its source sheet; check, since a kernel does not
    for idx, field, n in ((lgn_to_retina, lgn_field, n_retina), (v1_to_lgn, aff_field, n_lgn)):
        lo, hi = idx.min() + field.dy.min(), idx.max() + field.dy.max()
        if lo < 0 or hi >= n:
            raise ValueError("a connection field reaches past its source sheet; the sheets' margins are too small")
    return GCALGeometry(area=float(area), v1_density=float(v1_density), lgn_density=float(lgn_density),
                        retina_density=float(retina_density), n_v1=n_v1, n_lgn=n_lgn, n_retina=n_retina,
                        lgn_side=lgn_side, retina_side=retina_side, lgn_to_retina=lgn_to_retina,
                        v1_to_lgn=v1_to_lgn, lgn_field=lgn_field, gc_field=disk_offsets(gc_radius, lgn_density),
                        aff_field=aff_field, exc_field=disk_offsets(exc_radius, v1_density),
                        inh_field=disk_offsets(inh_radius, v1_density))


def lateral_inside(n: int, field: Disk) -> np.ndarray:
    """(n*n, P) bool: which of each unit's lateral offsets lie inside the n x n sheet."""
    r, c = np.divmod(np.arange(n * n), n)
    rr = r[:, None] + field.dy[None, :]
    cc = c[:, None] + field.dx[None, :]
    return (rr >= 0) & (rr < n) & (cc >= 0) & (cc < n)


@dataclass(frozen=True)
class DiskRows:
    """A disk's offsets grouped by row: row q has offset dy[q] and the columns
    -half_width[q] .. half_width[q], stored from index start[q] of the disk's offset list."""

    dy: np.ndarray
    half_width: np.ndarray
    start: np.ndarray


def disk_rows(disk: Disk) -> DiskRows:
    """The rows of ``disk`` (its offsets are row-major, each row a symmetric run of columns)."""
    rows = np.unique(disk.dy)
    start = np.searchsorted(disk.dy, rows).astype(np.int32)
    half = np.array([disk.dx[disk.dy == r].max() for r in rows], np.int32)
    for r, s, h in zip(rows, start, half):  # the kernels index a row's offsets as start + dx + half
        if not np.array_equal(disk.dx[s:s + 2 * h + 1], np.arange(-h, h + 1)) or disk.dy[s:s + 2 * h + 1].min() != r:
            raise ValueError("a disk's offsets must be row-major with each row a symmetric run of columns")
    return DiskRows(rows.astype(np.int32), half, start)


#: Row widths of a :class:`PatchLayout` are multiples of this: 8 float32 lanes (AVX2), so the
#: compiler's vectorised inner loop has no scalar remainder.
PATCH_LANES = 8


@dataclass(frozen=True)
class PatchLayout:
    """A disk's offsets in a zero-padded square patch, the kernels' weight layout.

    Row q (dy = q - half) holds the columns dx = -half .. -half + width - 1 at
    slots q * width + dx + half; the slots outside the disk hold weight 0.  A
    field sum then runs over ``rows`` contiguous runs of ``width`` weights and
    ``width`` source values (one source row each), which the compiler
    vectorises; over the disk's offset list (an index per term) it does not.
    The extra slots cost nothing in the result: weight 0 times a finite
    source is 0.
    """

    half: int
    rows: int
    width: int
    slot: np.ndarray  # (P,) int32: the slot of each of the disk's offsets

    @property
    def size(self) -> int:
        return self.rows * self.width

    @property
    def overhang(self) -> int:
        """Columns a patch row reads right of the disk: the source needs this much margin (or
        finite values there)."""
        return self.width - (2 * self.half + 1)

    def scatter(self, w: np.ndarray) -> np.ndarray:
        """(..., P) weights on the disk's offsets -> (..., size) on the patch (0 off the disk)."""
        out = np.zeros(w.shape[:-1] + (self.size,), np.float32)
        out[..., self.slot] = w
        return out

    def gather(self, patch: np.ndarray) -> np.ndarray:
        """(..., size) -> (..., P): the inverse of :meth:`scatter`."""
        return np.ascontiguousarray(patch[..., self.slot])


def patch_layout(disk: Disk, lanes: int = PATCH_LANES) -> PatchLayout:
    """The padded square patch of ``disk`` (:class:`PatchLayout`), rows rounded up to ``lanes``."""
    half = int(max(np.abs(disk.dy).max(), np.abs(disk.dx).max())) if disk.size else 0
    width = -(-(2 * half + 1) // lanes) * lanes
    slot = ((disk.dy + half) * width + disk.dx + half).astype(np.int32)
    return PatchLayout(half, 2 * half + 1, width, slot)
