"""Relaxation below threshold (docs/phase_transition.md, "Critical slowing-down") and fold
counting: the lattice theory against independent sums, the SOM kernel against the theory,
fold counts of maps folded by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cortexsim.analysis import order_parameters as op
from cortexsim.analysis import relaxation as rx
from cortexsim.errors import ConfigError
from cortexsim.sweeps.relaxation import bulge_decay, critical_period, input_variance, unwinding_time


def test_kernel_transform_matches_a_direct_sum_and_the_continuum():
    # direct double loop over the disc |d| <= truncate sigma (independent of kernel_offsets' row logic)
    sigma, trunc, shape = 1.3, 2.5, (20, 20)
    k = rx.mode_wavevector((3, 1), shape)
    r = int(trunc * sigma) + 1
    direct = sum(math.exp(-(a * a + b * b) / (2 * sigma ** 2)) * math.cos(k[0] * a + k[1] * b)
                 for a in range(-r, r + 1) for b in range(-r, r + 1) if a * a + b * b <= (trunc * sigma) ** 2)
    assert rx.kernel_transform(k, sigma, trunc, shape) == pytest.approx(direct, rel=1e-12)
    # wide truncation, smooth kernel: Poisson summation gives the continuum transform
    kk = float(np.linalg.norm(rx.mode_wavevector((3, 1), (64, 64))))
    k64 = rx.mode_wavevector((3, 1), (64, 64))
    assert rx.kernel_transform(k64, 2.0, 6.0, (64, 64)) == pytest.approx(
        2 * math.pi * 4.0 * math.exp(-4.0 * kk ** 2 / 2), rel=1e-6)
    # a small torus: each unit once (the window is clipped), so H0 sums over at most H*W offsets
    offs = rx.kernel_offsets(3.0, 4.0, (6, 6))
    assert len(offs) == 36 and len({tuple(o) for o in np.mod(offs, 6)}) == 36


def test_laplacian_symbol_is_the_five_point_stencil():
    shape = (12, 10)
    n = (2, 3)
    z = np.cos(rx.mode_phase(n, shape))
    lap = sum(np.roll(z, s, axis=a) for a in (0, 1) for s in (1, -1)) - 4 * z
    assert np.allclose(lap, -rx.laplacian_symbol(rx.mode_wavevector(n, shape)) * z, atol=1e-12)


def test_mode_projection_and_nearest_mode():
    shape = (32, 32)
    z = 0.3 * np.cos(rx.mode_phase((3, 2), shape)) + 0.2 * np.sin(rx.mode_phase((3, 2), shape)) \
        + 0.5 * np.cos(rx.mode_phase((1, 4), shape))
    assert rx.mode_projection(z, (3, 2)) == pytest.approx(0.3, abs=1e-12)
    assert rx.nearest_mode(math.sqrt(2) / 2.0, shape) == (3, 2)     # |k| = 0.708 = k* to 0.1 %


def test_fit_relaxation_recovers_a_known_decay():
    rng = np.random.default_rng(0)
    t = np.arange(0, 3000, 50.0)
    a = 0.1 * np.exp(-t / 700.0) + 0.002 * rng.standard_normal((12, t.size))
    fit = rx.fit_relaxation(t, a, 0.1)
    assert fit.tau == pytest.approx(700.0, rel=0.03)
    assert 0 < fit.tau_err < 30
    assert fit.t_max == pytest.approx(1.5 * 700, abs=60)


def test_imposed_bulge_decays_at_the_lattice_rate():
    """Serial SOM kernel on a 12 x 12 torus, sigma_h = 1, truncate = 2 (the truncation removes
    13 % of the Gaussian's mass and the lattice Laplacian moves K2 by 9 %): the mean
    amplitude of an imposed cos(k.r) decays with the lattice theory's tau within 12 %,
    while the continuum formula (2 pi sigma^2, k^2) is 24 % off and would fail."""
    L, sigma, trunc, eps = 12, 1.0, 2.0, 0.005
    n = rx.nearest_mode(math.sqrt(2) / sigma, (L, L))
    zeta = 0.5 * rx.mode_threshold_variance(n, sigma, (L, L), trunc)
    s = math.sqrt(3 * zeta)
    tau_th = rx.relaxation_time(n, zeta, sigma, eps, (L, L), trunc)
    k = float(np.linalg.norm(rx.mode_wavevector(n, (L, L))))
    h0_c = 2 * math.pi * sigma ** 2
    tau_continuum = L * L / (eps * (h0_c - zeta * k ** 2 * h0_c * math.exp(-sigma ** 2 * k ** 2 / 2)))
    assert abs(tau_continuum / tau_th - 1) > 0.2     # the test can tell the two apart
    run = bulge_decay(s, sigma, eps, L, n, amplitude=0.1, steps=int(1.8 * tau_th) // 250 * 250, every=250,
                      seeds=range(8), truncate=trunc)
    assert run.tau_theory == pytest.approx(tau_th)
    assert input_variance(s, "uniform") == pytest.approx(zeta)
    fit = rx.fit_relaxation(run.t, run.a, 0.1)
    assert fit.tau == pytest.approx(tau_th, rel=0.12)


def _sheet(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.stack([x, y, np.zeros_like(x)], axis=-1)


def test_fold_count_on_constructed_folded_maps():
    L = 32
    rows, cols = np.mgrid[0:L, 0:L].astype(float)
    flat = _sheet(cols + 0.5, rows + 0.5)
    assert op.folds(flat, (L, L)).count == 0
    # one fold: a band of columns 8..15 mapped backwards (x = 24 - col there), on an open retina
    x = np.where((cols >= 8) & (cols < 16), 23.0 - cols, cols) + 0.5
    one = op.folds(_sheet(x, rows + 0.5), (None, None), torus=False)
    assert one.count == 1
    assert one.fraction == pytest.approx(7 * 31 / (31 * 31), abs=1e-12)   # the band's inner plaquettes
    # three separate reversed islands (blocks where the map is mirrored in x), torus sheet
    x3 = cols.copy()
    for c0, r0 in ((2, 3), (14, 18), (24, 6)):
        blk = (cols >= c0) & (cols < c0 + 5) & (rows >= r0) & (rows < r0 + 5)
        x3[blk] = (2 * c0 + 4) - cols[blk]
    f3 = op.folds(_sheet(x3 + 0.5, rows + 0.5), (float(L), float(L)))
    assert f3.count == 3
    # min_size removes a single flipped plaquette
    x1 = cols.copy()
    x1[10, 10], x1[10, 11] = x1[10, 11], x1[10, 10]
    single = _sheet(x1 + 0.5, rows + 0.5)
    assert op.folds(single, (float(L), float(L))).count == 1
    assert op.folds(single, (float(L), float(L)), min_size=2).count == 0


def test_unwinding_time():
    t = np.arange(0, 10) * 100
    assert unwinding_time(t, [3, 3, 2, 0, 1, 0, 0, 0, 0, 0]) == 500
    assert unwinding_time(t, [0] * 10) == 0
    assert unwinding_time(t, [3, 3, 2, 0, 0, 0, 0, 0, 0, 1]) is None


def test_bad_protocol_input_names_the_field():
    with pytest.raises(ConfigError, match="eps_drops"):
        critical_period([0.1], eps_start=0.05)
    with pytest.raises(ConfigError, match="amplitude"):
        bulge_decay(1.0, amplitude=0.0)
    with pytest.raises(ConfigError, match="steps"):
        bulge_decay(1.0, steps=10, every=100)
