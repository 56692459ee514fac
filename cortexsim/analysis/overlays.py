"""What a map drawing marks on top of the colours, measured once for every panel.

:mod:`cortexsim.viz` draws; it measures nothing.  A caller measures the
pinwheels and the iso-orientation lines here and passes them to
``plot_orientation_ocularity`` / ``plot_iso_orientation`` / ``plot_fig4``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cortexsim.analysis.contours import iso_orientation_contours
from cortexsim.analysis.fields import as_field
from cortexsim.analysis.pinwheels import find_pinwheels


@dataclass(frozen=True)
class MapOverlays:
    """Pinwheels as rows (y, x, charge ±1/2) and iso-orientation lines as (theta, [polylines (n, 2)])."""

    pinwheels: np.ndarray
    iso_lines: list[tuple[float, list[np.ndarray]]]
    step_deg: float


def map_overlays(phi_or_field: np.ndarray, q: np.ndarray | None = None, periodic: bool = True,
                 step_deg: float = 11.25) -> MapOverlays:
    """The pinwheels of ``q·exp(2iφ)`` (:func:`find_pinwheels`) and its iso-orientation lines every ``step_deg``.

    ``phi_or_field``: angles in radians with ``q`` (or None for unit
    selectivity), or the complex field itself.
    """
    arr = np.asarray(phi_or_field)
    if np.iscomplexobj(arr):
        field = arr
    else:
        field = np.exp(2j * arr.astype(float)) * (1.0 if q is None else np.asarray(q, dtype=float))
    field = as_field(field, periodic=periodic)  # an open sheet (GCAL) is not checked as a torus
    return MapOverlays(find_pinwheels(field, periodic=periodic), iso_orientation_contours(field, step_deg=step_deg),
                       float(step_deg))
