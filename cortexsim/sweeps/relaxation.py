"""Two protocols on the 2-D -> 3-D problem that measure time scales against the averaged
dynamics (docs/phase_transition.md): the decay of an imposed bulge below threshold
(:func:`bulge_decay`, critical slowing-down) and the unwinding of folds after s is
lowered at different learning rates of an annealed run (:func:`critical_period`).

Both drive :class:`cortexsim.SOM` (the serial Taichi kernel, many steps per call) with
:class:`~cortexsim.features.cortical.CorticalFeatures` (q = 0, z uniform on [-s, s] or
binary z = +-s) on an L x L torus in lattice units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..analysis import order_parameters as op
from ..analysis import relaxation as rx
from ..errors import ConfigError
from ..validation import check_choice, check_int, check_number
from .protocols import Segment, segments


def input_variance(s: float, z_mode: str) -> float:
    """zeta = <z^2>: s^2 / 3 for z uniform on [-s, s], s^2 for binary z = +-s."""
    return s * s / 3 if z_mode == "uniform" else s * s


@dataclass(frozen=True)
class BulgeDecay:
    """Amplitudes ``a`` (seeds x samples, :func:`rx.mode_projection`) of the imposed mode
    ``n`` at steps ``t`` after imposing a0 cos(k.r) on the flat sheet, and the linear
    theory's relaxation time ``tau_theory`` (steps)."""

    s: float
    n: tuple[int, int]
    a0: float
    t: np.ndarray
    a: np.ndarray
    tau_theory: float


def bulge_decay(s: float, sigma_h: float = 2.0, epsilon: float = 0.002, L: int = 32,
                n: tuple[int, int] | None = None, amplitude: float = 0.1, steps: int = 100_000,
                every: int = 1000, seeds: Sequence[int] = (0, 1, 2, 3), z_mode: str = "uniform",
                truncate: float = 4.0, arch: str = "cpu") -> BulgeDecay:
    """Impose z(r) = amplitude cos(k.r) on the flat sheet w = (r + 1/2, 0) (x, y exact, no
    noise), train at fixed (s, sigma_h, eps) and record the mode's amplitude every
    ``every`` steps, for each seed.  ``n`` None: the allowed torus mode nearest
    k* = sqrt(2) / sigma_h.  Prediction: a(t) = a0 exp(-t / tau),
    tau = N / (eps (H0 - zeta K2 h_hat)) (:func:`rx.relaxation_time`)."""
    import cortexsim
    from ..features.cortical import CorticalFeatures

    check_number(s, "s", 0.0)
    check_number(amplitude, "amplitude", 0.0, low_open=True)
    check_number(epsilon, "epsilon", 0.0, 1.0, low_open=True)
    check_int(every, "every", 1)
    check_int(steps, "steps", every)
    check_choice(z_mode, "z_mode", ("uniform", "binary"))
    shape = (L, L)
    mode = rx.nearest_mode(math.sqrt(2) / sigma_h, shape) if n is None else tuple(n)
    src = CorticalFeatures(extent=(L, L), q=0.0, z=float(s), z_mode=z_mode)
    rows, cols = np.mgrid[0:L, 0:L]
    bulge = amplitude * np.cos(rx.mode_phase(mode, shape))
    runs = []
    for seed in seeds:
        m = cortexsim.SOM(shape=shape, sigma=float(sigma_h), epsilon=float(epsilon), n_steps=1,
                          init="retinotopic", random_state=int(seed), arch=arch, truncate=float(truncate))
        m.fit(src)  # one step, to set the model up; the weights are replaced next
        w = np.zeros((L, L, 5), np.float32)
        w[..., 0], w[..., 1] = cols + 0.5, rows + 0.5
        w[..., 4] = bulge
        m.weights_ = w
        m.t_ = 0
        amps = [rx.mode_projection(w[..., 4], mode)]
        for _ in range(steps // every):
            m.train_steps(src, every)
            amps.append(rx.mode_projection(m.weights_[..., 4], mode))
        runs.append(amps)
    t = every * np.arange(steps // every + 1, dtype=np.float64)
    tau = rx.relaxation_time(mode, input_variance(s, z_mode), sigma_h, epsilon, shape, truncate)
    return BulgeDecay(float(s), mode, float(amplitude), t, np.asarray(runs), float(tau))


@dataclass(frozen=True)
class FoldSurvival:
    """One drop of :func:`critical_period`: ``eps_at_drop``, ``step_at_drop`` (of the annealed
    run), folds and reversed-plaquette fraction just before the drop and after
    ``steps_after`` more steps, ``unwinding_steps`` (steps after the drop until the fold
    count reached 0 for good; None if folds remain at the end) and the trace
    (``t`` steps after the drop, ``folds``)."""

    eps_at_drop: float
    step_at_drop: int
    folds_before: int
    fraction_before: float
    folds_after: int
    fraction_after: float
    unwinding_steps: int | None
    t: np.ndarray
    folds: np.ndarray


def unwinding_time(t: np.ndarray, folds: np.ndarray) -> int | None:
    """First sample time after which the fold count stays 0 (None if the last sample has folds)."""
    folds = np.asarray(folds)
    if folds.size == 0 or folds[-1] > 0:
        return None
    nonzero = np.nonzero(folds > 0)[0]
    return int(t[0]) if nonzero.size == 0 else int(t[nonzero[-1] + 1])


def critical_period(eps_drops: Sequence[float], sigma_h: float = 1.0, L: int = 32, s_high: float = 2.5,
                    s_low: float = 0.8, eps_start: float = 0.05, plateau_steps: int = 60_000,
                    anneal_steps_per_halving: int = 40_000, steps_after: int = 250_000, every: int = 2000,
                    seed: int = 0, z_mode: str = "uniform") -> list[FoldSurvival]:
    """Train at ``s_high`` s* from the flat sheet, ``plateau_steps`` at ``eps_start`` (the folds
    form), then with eps annealed exponentially (halving every ``anneal_steps_per_halving``
    steps, eq. [8]); at each eps in ``eps_drops`` (decreasing, the first may equal
    ``eps_start``: a drop at the end of the plateau) take
    the sheet, lower s to ``s_low`` s* and continue at that eps, constant, for ``steps_after``
    steps, counting folds (:func:`op.folds`, regions of >= 2 reversed plaquettes) every
    ``every`` steps.  s* = theory's continuum threshold for sigma_h (constant here)."""
    from .protocols import theory_s_star

    drops = sorted((float(e) for e in eps_drops), reverse=True)
    if not drops or drops[0] > eps_start or drops[-1] <= 0:
        raise ConfigError("eps_drops", f"must be one or more values in (0, eps_start = {eps_start}], got "
                                       f"{list(eps_drops)!r}")
    check_int(every, "every", 1)
    check_int(steps_after, "steps_after", every)
    s_star = theory_s_star(sigma_h, z_mode)
    periods = (float(L), float(L))
    out: list[FoldSurvival] = []
    plateau = segments([Segment(s_high * s_star, plateau_steps, sigma_h, eps_start)], L=L, every=every,
                       seed=seed, z_mode=z_mode)
    weights = plateau.segment_weights[-1]
    eps_now, step_now = eps_start, plateau_steps
    for k, eps_d in enumerate(drops):
        # a whole number of sampling intervals, so that the segment ends exactly at eps_d
        n_anneal = every * int(round(anneal_steps_per_halving * math.log2(eps_now / eps_d) / every))
        if n_anneal > 0:
            proto = [Segment(s_high * s_star, n_anneal, sigma_h, (eps_now, eps_d))]
            tr = segments(proto, L=L, every=every, seed=seed + 1000 * (k + 1), z_mode=z_mode, weights=weights)
            weights = tr.segment_weights[-1]
            step_now += n_anneal
        eps_now = eps_d
        before = op.folds(weights, periods, min_size=2)
        after = segments([Segment(s_low * s_star, steps_after, sigma_h, eps_d)], L=L, every=every,
                         seed=10_000 + 100 * seed + k, z_mode=z_mode, weights=weights)
        t = np.concatenate([[0], every * np.arange(1, len(after.folds) + 1)])
        folds = np.concatenate([[before.count], after.folds])
        end = op.folds(after.segment_weights[-1], periods, min_size=2)
        out.append(FoldSurvival(eps_d, step_now, before.count, before.fraction, int(folds[-1]), end.fraction,
                                unwinding_time(t, folds), t, folds))
    return out
