"""Experiments that need more than one preset run: the hysteresis of buckling
(train above threshold, then lower s), piecewise protocols s(t), sigma_h(t),
eps(t) (:func:`segments`), long stationary runs near threshold
(:func:`stationary_run`), plus the theory's numbers.

All drive :class:`cortexsim.SOM` directly on the 2-D -> 3-D problem
(:class:`~cortexsim.features.cortical.CorticalFeatures` with q = 0, z uniform on
[-s, s] or binary z = +-s), on an L x L torus in lattice units, started flat.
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


def lattice_threshold(sigma_h: float, L: int, z_mode: str = "uniform") -> tuple[float, float]:
    """Threshold of the modes a finite L x L torus allows, k = 2 pi n / L (n integer pairs).

    The flat sheet loses stability when zeta = <z^2> reaches zeta* / max_n g(k_n),
    g(k) = x e^(1 - x), x = sigma_h^2 k^2 / 2 (docs/phase_transition.md); on a finite
    torus the max runs over the allowed k_n only, so the threshold can only rise above the
    continuum value.  Returns (p*, k of the first unstable mode) with p* the spread
    (s for z uniform on [-s, s], z0 for binary z = +-z0) at that threshold.
    """
    n = np.arange(-L // 2, L // 2)
    k = 2 * np.pi * np.hypot(n[:, None], n[None, :]) / L
    x = sigma_h ** 2 * k ** 2 / 2
    g = x * np.exp(1 - x)
    i = np.unravel_index(np.argmax(g), g.shape)
    zeta = math.e / 2 * sigma_h ** 2 / float(g[i])
    return (math.sqrt(3 * zeta) if z_mode == "uniform" else math.sqrt(zeta)), float(k[i])


class _Shifted:
    """An exponential schedule that starts at step ``t0`` of the model's clock, so that
    one protocol segment can anneal sigma_h or eps from its own start (eq. [10])."""

    def __init__(self, value, n_steps: int, t0: int, name: str):
        from ..schedules import ExponentialSchedule

        self._base = ExponentialSchedule.from_value(value, max(1, n_steps), name)
        self._t0 = t0
        self.initial, self.final = self._base.initial, self._base.final

    def values(self, t0: int, t1: int) -> np.ndarray:
        return self._base.values(t0 - self._t0, t1 - self._t0)

    def __call__(self, t: int) -> float:
        return float(self.values(t, t + 1)[0])


@dataclass(frozen=True)
class Segment:
    """One stage of a protocol: ``steps`` steps at spread ``s`` with neighbourhood
    width ``sigma`` and learning rate ``epsilon``, each a number (constant) or an
    (initial, final) pair annealed exponentially over the segment (eqs. [8], [10])."""

    s: float
    steps: int
    sigma: float | tuple[float, float] = 2.0
    epsilon: float | tuple[float, float] = 0.05


@dataclass(frozen=True)
class Trace:
    """Samples every ``every`` steps along a :func:`segments` protocol: ``steps``,
    ``segment`` (index), ``s``, ``sigma``, ``rms`` (of z), ``folds``
    (:func:`op.fold_count`, ``min_size`` 2), and ``z`` the (H, W) columnar fields;
    ``segment_weights`` the (H, W, 5) weights at the end of each segment."""

    steps: np.ndarray
    segment: np.ndarray
    s: np.ndarray
    sigma: np.ndarray
    rms: np.ndarray
    folds: np.ndarray
    z: np.ndarray
    segment_weights: list


def segments(protocol: Sequence[Segment], L: int = 32, every: int = 2000, seed: int = 0,
             arch: str = "cpu", z_mode: str = "uniform", weights: np.ndarray | None = None) -> Trace:
    """Train one sheet through ``protocol`` in turn, from the flat sheet (plus 0.01 noise
    in z to seed the instability) or from ``weights``; record z and the in-plane folds."""
    from ..features.cortical import CorticalFeatures

    first = protocol[0]
    m, _ = _model(L, 2.0, 0.05, float(first.s), seed, arch, z_mode)
    if weights is None:
        w = _flat_sheet(L)
        w[..., 4] = 0.01 * np.random.default_rng([seed, 5]).standard_normal((L, L))
    else:
        w = np.array(weights, np.float32)
    m.weights_ = w
    rec: dict[str, list] = {k: [] for k in ("steps", "segment", "s", "sigma", "rms", "folds", "z")}
    ends: list[np.ndarray] = []
    for j, seg in enumerate(protocol):
        src = CorticalFeatures(extent=(L, L), q=0.0, z=float(seg.s), z_mode=z_mode)
        m.sigma_schedule_ = _Shifted(seg.sigma, seg.steps, m.t_, "sigma")
        m.epsilon_schedule_ = _Shifted(seg.epsilon, seg.steps, m.t_, "epsilon")
        for _ in range(max(1, seg.steps // every)):
            m.train_steps(src, every)
            wt = m.weights_
            rec["steps"].append(m.t_)
            rec["segment"].append(j)
            rec["s"].append(float(seg.s))
            rec["sigma"].append(m.sigma_schedule_(m.t_ - 1))
            rec["rms"].append(op.columnar_rms(wt[..., 4]))
            rec["folds"].append(op.fold_count(wt, periods=(float(L), float(L)), min_size=2))
            rec["z"].append(wt[..., 4].copy())
        ends.append(m.weights_)
    return Trace(*(np.asarray(rec[k]) for k in ("steps", "segment", "s", "sigma", "rms", "folds", "z")), ends)


@dataclass(frozen=True)
class Stationary:
    """Late phase of one run at fixed parameters: ``static_rms`` (rms of the
    time-averaged z, the order parameter), the same over the first and second halves
    of the averaging window (``static_rms_halves``; stationarity: they agree when the
    transient is over), ``rms`` (late-phase mean of the instantaneous rms) and
    ``mode_power`` (critical shell |k| = sqrt(2)/sigma_h +- 25 %)."""

    s: float
    epsilon: float
    static_rms: float
    static_rms_halves: tuple[float, float]
    rms: float
    mode_power: float


def stationary_run(s: float, sigma_h: float = 2.0, epsilon: float = 0.05, transient: int = 100_000,
                   average: int = 100_000, every: int = 2000, seed: int = 0, L: int = 32,
                   z_mode: str = "uniform", arch: str = "cpu") -> Stationary:
    """Train at fixed (s, sigma_h, eps) from flat for ``transient`` steps, then average
    the columnar field z over ``average`` more.  The learning rate sets both the noise
    (the stationary variance of each mode is proportional to eps) and the time scale
    (relaxation time ~ 1 / (eps |gamma|)), so a smaller eps needs a proportionally longer run."""
    tr = segments([Segment(s, transient, sigma_h, epsilon), Segment(s, average, sigma_h, epsilon)],
                  L=L, every=every, seed=seed, arch=arch, z_mode=z_mode)
    late = tr.z[tr.segment == 1]
    h = len(late) // 2
    k_star = math.sqrt(2) / sigma_h
    return Stationary(float(s), float(epsilon), op.columnar_rms(late.mean(axis=0)),
                      (op.columnar_rms(late[:h].mean(axis=0)), op.columnar_rms(late[h:].mean(axis=0))),
                      float(np.mean(tr.rms[tr.segment == 1])), op.mode_power(list(late), k_star))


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
    m.weights_ = w
    rec: dict[str, list] = {"steps": [], "s": [], "rms": [], "folds": []}
    ends: list[np.ndarray] = []
    t = 0
    for s in s_values:
        src = CorticalFeatures(extent=(L, L), q=0.0, z=float(s), z_mode=z_mode)
        for _ in range(max(1, steps_each // every)):
            m.train_steps(src, every)
            t += every
            wt = m.weights_
            rec["steps"].append(t)
            rec["s"].append(float(s))
            rec["rms"].append(op.columnar_rms(wt[..., 4]))
            rec["folds"].append(op.fold_count(wt, periods=(float(L), float(L)), min_size=2))
        ends.append(m.weights_)
    return Hysteresis(*(np.asarray(rec[k]) for k in ("steps", "s", "rms", "folds")), ends)


CASE_COMPONENT = {"uniform": 4, "binary": 4, "orientation": 2}


@dataclass(frozen=True)
class GrowthRate:
    """Measured exponential rate (per step) of one seeded mode and the theory's
    rate (eps 2 pi sigma_h^2 / N) (zeta / zeta_k - 1) for it; ``t``, ``a`` the samples."""

    p: float
    rate: float
    rate_theory: float
    t: np.ndarray
    a: np.ndarray


def growth_rate(p: float, case: str = "binary", sigma_h: float = 2.0, epsilon: float = 0.01, L: int = 32,
                n: tuple[int, int] = (2, 3), amplitude: float = 0.1, steps: int = 40_000, every: int = 1000,
                window: tuple[float, float] = (0.3, 2.5), seed: int = 0, arch: str = "cpu") -> GrowthRate:
    """Linear stability of the flat sheet measured directly: seed the single mode
    c(r) = A0 cos(k.r), k = 2 pi (n_x, n_y) / L, in the columnar component, train at
    spread ``p`` and fit a(t) = a0 e^(rate t) to its amplitude
    a(t) = (2/N) |sum_r c(r) e^(-i k.r)| while window[0] A0 <= a <= window[1] A0
    (above the eps-noise floor, below the nonlinear regime).  The averaged dynamics
    (docs/phase_transition.md) predicts

        rate = (eps 2 pi sigma_h^2 / N) (zeta g(k) / zeta* - 1),  zeta* = (e/2) sigma_h^2,

    so rate(p^2) is a straight line through zero at the flat state's instability point,
    whatever the order of the transition.  ``case``: ``uniform`` (z on [-p, p], zeta = p^2/3),
    ``binary`` (z = +-p, zeta = p^2), ``orientation`` (fixed q = p, seeded in q cos 2phi,
    zeta = p^2/2 per component)."""
    import cortexsim
    from ..features.cortical import CorticalFeatures

    if case == "orientation":
        src = CorticalFeatures(extent=(L, L), q=float(p), z=0.0, z_mode="binary")
        zeta = p * p / 2
    else:
        src = CorticalFeatures(extent=(L, L), q=0.0, z=float(p), z_mode=case)
        zeta = p * p / 3 if case == "uniform" else p * p
    comp = CASE_COMPONENT[case]
    m = cortexsim.SOM(shape=(L, L), sigma=float(sigma_h), epsilon=float(epsilon), n_steps=1,
                      init="retinotopic", random_state=seed, arch=arch)
    m.fit(src)
    rows, cols = np.mgrid[0:L, 0:L]
    phase = 2 * np.pi * (n[1] * (cols + 0.5) + n[0] * (rows + 0.5)) / L
    w = _flat_sheet(L)
    w[..., comp] = amplitude * np.cos(phase)
    m.weights_ = w
    m.t_ = 0
    ts, amps = [0], [amplitude]
    for _ in range(steps // every):
        m.train_steps(src, every)
        c = m.weights_[..., comp].astype(np.float64)
        ts.append(m.t_)
        amps.append(float(2 * abs(np.sum(c * np.exp(-1j * phase))) / (L * L)))
    t, a = np.asarray(ts, float), np.asarray(amps)
    # the linear regime: from the start until a first leaves the window (noise floor or saturation)
    inside = (a >= window[0] * amplitude) & (a <= window[1] * amplitude)
    last = int(np.argmin(inside)) if not inside.all() else len(a)
    last = max(last, 3)
    rate = float(np.polyfit(t[:last], np.log(a[:last]), 1)[0])
    k = 2 * np.pi * math.hypot(*n) / L
    x = sigma_h ** 2 * k ** 2 / 2
    rate_th = epsilon * 2 * np.pi * sigma_h ** 2 / (L * L) * (zeta * x * math.exp(1 - x) / (math.e / 2 * sigma_h ** 2) - 1)
    return GrowthRate(float(p), rate, float(rate_th), t, a)
