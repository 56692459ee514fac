"""The buckling transition of a small sheet against the linear-stability theory,
and the sub-map detector of the inverted hierarchy on hand-built maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cortexsim.analysis import order_parameters as op
from cortexsim.analysis.hierarchy import find_submaps
from cortexsim.sweeps.protocols import (Segment, growth_rate, lattice_threshold, segments, theory_s_star,
                                       theory_wavelength)

SIGMA_H = 2.0
L = 32


def test_theory_numbers():
    assert theory_s_star(1.0) == pytest.approx(2.0193, rel=1e-4)          # sqrt(3e/2)
    assert theory_s_star(1.0, "binary") == pytest.approx(1.1658, rel=1e-4)  # sqrt(e/2)
    assert theory_wavelength(1.0) == pytest.approx(4.4429, rel=1e-4)        # sqrt(2) pi


def test_lattice_threshold_of_the_32_torus_is_the_continuum_one():
    """The 32x32 torus allows n = (2, 3), |k| = 2 pi sqrt(13) / 32 = 0.708 = k* (sigma_h = 2), so
    finite size cannot shift the threshold there; on a 10x10 torus the nearest mode, |k| = 0.63, misses k*, so its
    threshold lies above the continuum one."""
    p32, k32 = lattice_threshold(SIGMA_H, 32, "binary")
    assert p32 == pytest.approx(theory_s_star(SIGMA_H, "binary"), rel=1e-4)
    assert k32 == pytest.approx(math.sqrt(2) / SIGMA_H, rel=2e-3)
    p10, _ = lattice_threshold(SIGMA_H, 10, "binary")
    assert p10 > 1.01 * theory_s_star(SIGMA_H, "binary")


@pytest.mark.slow
def test_growth_rate_of_a_seeded_mode_changes_sign_at_the_binary_threshold():
    """Binary z: a seeded k* mode decays below z* and grows above it; the straight line
    rate(p^2) crosses zero within 5 % of z* and its slope is the theory's within 25 %."""
    zs = theory_s_star(SIGMA_H, "binary")
    g = [growth_rate(r * zs, "binary", amplitude=0.2, window=(0.3, 2.0), seed=sd)
         for r in (0.85, 0.9, 1.1, 1.15) for sd in (0, 1)]
    assert all(x.rate < 0 for x in g if x.p < zs) and all(x.rate > 0 for x in g if x.p > zs)
    p2 = np.array([x.p for x in g]) ** 2
    a, b = np.polyfit(p2, [x.rate for x in g], 1)
    a_th = np.polyfit(p2, [x.rate_theory for x in g], 1)[0]
    assert math.sqrt(-b / a) == pytest.approx(zs, rel=0.05)
    assert a == pytest.approx(a_th, rel=0.25)


@pytest.mark.slow
def test_ocular_columns_persist_below_threshold_only_after_crossing():
    """Hysteresis of the (weakly first-order) ocular-dominance transition: after 1.1 z* the
    columns survive at 0.97 z* as a stationary static pattern; at 0.97 z* from flat, none forms."""
    zs = theory_s_star(SIGMA_H, "binary")
    lo = 0.97 * zs
    crossed = segments([Segment(1.1 * zs, 200_000, SIGMA_H, 0.01), Segment(lo, 300_000, SIGMA_H, 0.01)],
                       every=5000, seed=1, z_mode="binary")
    never = segments([Segment(lo, 500_000, SIGMA_H, 0.01)], every=5000, seed=1, z_mode="binary")
    late_c = crossed.z[crossed.segment == 1][30:]   # the last 150k steps at 0.97 z*
    late_n = never.z[-30:]
    static_c = op.columnar_rms(late_c.mean(axis=0))
    static_n = op.columnar_rms(late_n.mean(axis=0))
    assert static_c > 0.2 * zs
    assert static_n < 0.1 * zs
    # stationary, not a slow decay: the two halves of the late window agree within 15 %
    h = len(late_c) // 2
    assert op.columnar_rms(late_c[h:].mean(axis=0)) == pytest.approx(op.columnar_rms(late_c[:h].mean(axis=0)), rel=0.15)


def _run(ratio: float, seed: int, steps: int, every: int = 2000) -> list[np.ndarray]:
    import cortexsim
    from cortexsim.features.cortical import CorticalFeatures

    src = CorticalFeatures(extent=(L, L), q=0.0, z=ratio * theory_s_star(SIGMA_H), z_mode="uniform")
    m = cortexsim.SOM(shape=(L, L), sigma=SIGMA_H, epsilon=0.05, n_steps=every, init="retinotopic",
                      random_state=seed, arch="cpu")
    m.fit(src)
    m.train_steps(src, steps // 2)
    snaps = []
    for _ in range(steps // 2 // every):
        m.train_steps(src, every)
        snaps.append(m.weights_[..., 4])
    return snaps


@pytest.mark.slow
def test_small_sheet_stays_flat_below_and_buckles_above_threshold():
    """0.8 s*: only fluctuations (the time-averaged field is nearly flat); 1.3 s*: a static
    pattern; the critical wavelength, from the fluctuation spectra below threshold, within 15 %."""
    ratios = (0.7, 0.8, 0.85, 0.9, 0.95)
    seeds = (1, 2)
    per_seed = {r: [_run(r, seed=sd, steps=100_000) for sd in seeds] for r in (*ratios, 1.3)}
    static = {r: np.mean([op.columnar_rms(np.mean(s, axis=0)) for s in v]) for r, v in per_seed.items()}
    flucts = {r: np.mean([op.fluctuation_variance(s) for s in v]) for r, v in per_seed.items()}
    runs = {r: [c for s in v for c in s] for r, v in per_seed.items()}  # spectra: pooled over seeds
    s_star = theory_s_star(SIGMA_H)
    # buckled: the static pattern is a sizeable fraction of the input spread and far above the
    # flat state's residue
    assert static[1.3] > 0.2 * 1.3 * s_star
    assert static[1.3] > 8 * static[0.8]
    # below threshold the sheet is flat up to reversible fluctuations, which grow towards s*
    assert static[0.8] < 0.1 * 0.8 * s_star
    assert flucts[0.7] < flucts[0.8] < flucts[0.85] < flucts[0.9]
    # which mode goes unstable first: per-shell critical variances from the spectra below s*
    zetas, spectra = [], []
    for r in ratios:
        k, P = op.shell_spectrum(runs[r])
        zetas.append((r * s_star) ** 2 / 3)
        spectra.append(P)
    k_star_th = math.sqrt(2) / SIGMA_H
    band = (k > 0.4 * k_star_th) & (k < 2.0 * k_star_th)
    k_star, zeta_star = op.critical_wavenumber(k[band], op.critical_modes(zetas, [P[band] for P in spectra]))
    assert 2 * math.pi / k_star == pytest.approx(theory_wavelength(SIGMA_H), rel=0.15)
    assert math.sqrt(3 * zeta_star) == pytest.approx(s_star, rel=0.15)


def _tile(h: int, w: int, extent: float) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = np.mgrid[0:h, 0:w]
    return (cols + 0.5) * extent / w, (rows + 0.5) * extent / h


def test_two_sub_maps_each_filling_xy_are_found():
    """Sheet halves at z = -5 and z = +5, each a complete retinotopic map of (x, y)."""
    w = np.zeros((32, 32, 5))
    x, y = _tile(32, 16, 8.0)
    w[:, :16, 0], w[:, :16, 1], w[:, :16, 4] = x, y, -5.0
    w[:, 16:, 0], w[:, 16:, 1], w[:, 16:, 4] = x, y, 5.0
    sm = find_submaps(w, (8.0, 8.0))
    assert sm.count == 2
    assert sorted(np.round(sm.levels)) == [-5, 5]
    assert (sm.coverage > 0.95).all() and (sm.labels >= 0).all()


def test_columns_of_the_normal_hierarchy_are_not_sub_maps():
    """One retinotopic map with narrow ocular-dominance stripes: each stripe covers only a band."""
    w = np.zeros((32, 32, 5))
    w[..., 0], w[..., 1] = _tile(32, 32, 32.0)
    w[..., 4] = np.where((np.arange(32) // 4) % 2 == 0, -1.0, 1.0)[None, :]
    sm = find_submaps(w, (32.0, 32.0))
    assert len(sm.levels) == 2
    assert sm.count == 0
    assert len(sm.size) == 8  # eight stripes found, none fills (x, y)
