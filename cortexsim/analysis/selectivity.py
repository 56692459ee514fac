"""Orientation selectivity ``q = |f|`` of the field ``f = q exp(2i phi)``.

Selectivity is normalised by its mean, ``q / <q>``.  Optical imaging shows
it lowest at pinwheels (Blasdel 1992; Maldonado et al. 1997), so we also
report ``<q at pinwheels> / <q>``.
"""

from __future__ import annotations

import numpy as np

from cortexsim.analysis.gradients import sample


def selectivity_map(field: np.ndarray) -> np.ndarray:
    """``q / <q>`` with ``q = |field|``."""
    q = np.abs(np.asarray(field))
    return q / q.mean()


def selectivity_statistics(field: np.ndarray, pinwheels: np.ndarray, periodic: bool = True,
                           from_angles: bool = False) -> dict:
    """Mean, coefficient of variation and pinwheel/mean ratio of the selectivity."""
    if from_angles:
        return {"mean": None, "cv": None, "at_pinwheels_over_mean": None,
                "reason": "map given as angles only: selectivity q is not known"}
    q = np.abs(np.asarray(field))
    qn = q / q.mean()
    at_pw = sample(qn, pinwheels[:, :2], periodic) if len(pinwheels) else np.empty(0)
    return {"mean": float(q.mean()), "cv": float(q.std() / q.mean()),
            "at_pinwheels_over_mean": float(at_pw.mean()) if at_pw.size else None}
