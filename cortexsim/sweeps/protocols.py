"""Experiments that need more than one preset run: the hysteresis of buckling
(train above threshold, then lower s), plus the theory's numbers.

Both drive :class:`cortexsim.SOM` directly on the 2-D -> 3-D problem
(:class:`~cortexsim.features.cortical.CorticalFeatures` with q = 0, z uniform on
[-s, s]) with constant sigma_h and epsilon, on an L x L torus in lattice units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..analysis import order_parameters as op


def theory_s_star(sigma_h: float, z_mode: str = "uniform") -> float:
    """Critical spread of the third input dimension: <z^2>* = (e/2) sigma_h^2, so
    s* = sqrt(3e/2) sigma_h for z uniform on [-s, s] and sqrt(e/2) sigma_h for z = +-s."""
    var_star = math.e / 2 * sigma_h ** 2
    return math.sqrt(3 * var_star) if z_mode == "uniform" else math.sqrt(var_star)


def theory_wavelength(sigma_h: float) -> float:
    """lambda* = 2 pi / k*, k* = sqrt(2) / sigma_h: lambda* = sqrt(2) pi sigma_h."""
    return math.sqrt(2) * math.pi * sigma_h


def theory_growth_rate(k: np.ndarray, s_over_s_star: float, sigma_h: float) -> np.ndarray:
    """Linear growth rate of mode k in units of eps * 2 pi sigma_h^2 / N:
    gamma(k) = (s/s*)^2 x e^(1 - x) - 1 with x = k^2 sigma_h^2 / 2 (docs/phase_transition.md)."""
    x = np.asarray(k) ** 2 * sigma_h ** 2 / 2
    return s_over_s_star ** 2 * x * np.exp(1 - x) - 1


def _flat_sheet(L: int) -> np.ndarray:
    rows, cols = np.mgrid[0:L, 0:L]
    w = np.zeros((L, L, 5), np.float32)
    w[..., 0], w[..., 1] = cols + 0.5, rows + 0.5
    return w


def _model(L: int, sigma_h: float, epsilon: float, s: float, seed: int, arch: str, z_mode: str = "uniform"):
    import cortexsim
    from ..features.cortical import CorticalFeatures

    src = CorticalFeatures(extent=(L, L), q=0.0, z=s, z_mode=z_mode)
    m = cortexsim.SOM(shape=(L, L), sigma=float(sigma_h), epsilon=float(epsilon), n_steps=1,
                      init="retinotopic", random_state=seed, arch=arch)
    m.fit(src)  # one step, to set the model up; the weights are replaced next
    return m, src


@dataclass(frozen=True)
class Hysteresis:
    """z rms and fold count along a protocol s(t): ``steps``, ``s`` (lattice
    units), ``rms``, ``folds`` sampled every ``every`` steps; ``segment_weights``
    the (H, W, 5) weights at the end of each s value's segment."""

    steps: np.ndarray
    s: np.ndarray
    rms: np.ndarray
    folds: np.ndarray
    segment_weights: list


def hysteresis(s_values: Sequence[float], steps_each: int, sigma_h: float = 2.0, L: int = 32,
               epsilon: float = 0.05, every: int = 2000, seed: int = 0, arch: str = "cpu",
               z_mode: str = "uniform") -> Hysteresis:
    """Train one sheet through the spreads ``s_values`` in turn (``steps_each`` steps each),
    starting flat; record the order parameter and the folds of the in-plane map.
    ``z_mode``: ``uniform`` (z on [-s, s]) or ``binary`` (z = +-s, ocular dominance)."""
    from ..features.cortical import CorticalFeatures

    m, _ = _model(L, sigma_h, epsilon, float(s_values[0]), seed, arch, z_mode)
    w = _flat_sheet(L)
    w[..., 4] = 0.01 * np.random.default_rng([seed, 5]).standard_normal((L, L))
    m.weights = w
    rec: dict[str, list] = {"steps": [], "s": [], "rms": [], "folds": []}
    ends: list[np.ndarray] = []
    t = 0
    for s in s_values:
        src = CorticalFeatures(extent=(L, L), q=0.0, z=float(s), z_mode=z_mode)
        for _ in range(max(1, steps_each // every)):
            m.train_steps(src, every)
            t += every
            wt = m.weights
            rec["steps"].append(t)
            rec["s"].append(float(s))
            rec["rms"].append(op.columnar_rms(wt[..., 4]))
            rec["folds"].append(op.fold_count(wt, periods=(float(L), float(L)), min_size=2))
        ends.append(m.weights)
    return Hysteresis(*(np.asarray(rec[k]) for k in ("steps", "s", "rms", "folds")), ends)
