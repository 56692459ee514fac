"""Order parameters on weights built by hand: known amplitudes, wavelengths, folds."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.analysis import order_parameters as op


def sheet(h: int = 32, w: int = 32, c=None, x=None, y=None) -> np.ndarray:
    """(H, W, 3) weights: retinotopic (x, y) = (col + .5, row + .5) plus a columnar field."""
    rows, cols = np.mgrid[0:h, 0:w].astype(float)
    out = np.zeros((h, w, 3))
    out[..., 0] = cols + 0.5 if x is None else x(rows, cols)
    out[..., 1] = rows + 0.5 if y is None else y(rows, cols)
    out[..., 2] = 0.0 if c is None else c(rows, cols)
    return out


def test_flat_sheet_has_zero_order_parameters():
    w = sheet(c=lambda r, c: np.full_like(r, 0.7))  # flat at any height
    c = op.columnar_field(w, 2)
    assert op.columnar_rms(c) == pytest.approx(0.0, abs=1e-12)
    assert np.isnan(op.peak_wavelength(c))
    assert op.fold_count(w, periods=(32.0, 32.0)) == 0
    assert op.fluctuation_variance([c, c, c]) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("amp, n_x, n_y", [(1.5, 4, 0), (0.3, 3, 2), (2.0, 0, 5)])
def test_sinusoidal_bulge_gives_its_amplitude_and_wavelength(amp, n_x, n_y):
    h = w = 32
    kx, ky = 2 * np.pi * n_x / w, 2 * np.pi * n_y / h
    wts = sheet(h, w, c=lambda r, c: amp * np.sin(kx * c + ky * r + 0.4))
    c = op.columnar_field(wts, 2)
    assert op.columnar_rms(c) == pytest.approx(amp / np.sqrt(2), rel=1e-9)
    assert op.columnar_amplitude(c) == pytest.approx(amp, rel=1e-9)
    assert op.peak_wavelength(c) == pytest.approx(2 * np.pi / np.hypot(kx, ky), rel=1e-9)
    # Parseval: the spectrum sums to the mean square
    assert op.columnar_spectrum(c).sum() == pytest.approx(amp ** 2 / 2, rel=1e-9)


def test_peak_wavelength_interpolates_between_two_modes():
    """Two equal modes at wavelengths 8 and 32/3 give the power-weighted mean k."""
    wts = sheet(c=lambda r, c: np.sin(2 * np.pi * 4 * c / 32) + np.sin(2 * np.pi * 3 * r / 32))
    k_mean = (2 * np.pi * 4 / 32 + 2 * np.pi * 3 / 32) / 2
    assert op.peak_wavelength(op.columnar_field(wts, 2)) == pytest.approx(2 * np.pi / k_mean, rel=1e-9)


def test_vector_rms_of_orientation_components():
    """(q cos 2phi, q sin 2phi) with constant q and phi varying: rms is q."""
    h = w = 16
    rows, cols = np.mgrid[0:h, 0:w]
    phi = np.pi * cols / w
    wts = np.zeros((h, w, 5))
    wts[..., 2], wts[..., 3] = 2.5 * np.cos(2 * phi), 2.5 * np.sin(2 * phi)
    assert op.columnar_rms(op.columnar_field(wts, (2, 3))) == pytest.approx(2.5, rel=1e-9)


def test_fold_count_counts_bands_of_reversed_orientation():
    """x = col + a sin(2 pi col / lam) with a k > 1 reverses dx/dcol in one band per period."""
    lam, a = 8, 2.0
    wts = sheet(x=lambda r, c: (c + a * np.sin(2 * np.pi * c / lam)) % 32)
    f = op.folds(wts, periods=(32.0, 32.0))
    assert f.count == 32 // lam
    expected_fraction = np.mean(1 + a * 2 * np.pi / lam * np.cos(2 * np.pi * (np.arange(32) + 0.5) / lam) < 0)
    assert 0 < f.fraction < 0.5
    assert f.fraction == pytest.approx(expected_fraction, abs=0.13)


def test_mirrored_map_and_periodic_wrap_are_not_folds():
    mirrored = sheet(x=lambda r, c: (31.5 - c))
    assert op.fold_count(mirrored, periods=(32.0, 32.0)) == 0
    shifted = sheet(x=lambda r, c: (c + 10.5) % 32)  # wraps round a periodic retina
    assert op.fold_count(shifted, periods=(32.0, 32.0)) == 0
    # without x's period the wrap is a (spurious) band of reversed orientation
    assert op.fold_count(shifted, periods=(None, 32.0)) == 1


def test_folds_across_torus_edge_are_one_region():
    """A reversed band that straddles the sheet's edge is counted once on a torus."""
    def x(r, c):
        xx = c.copy()
        band = (c < 2) | (c > 29)
        xx[band] = -c[band]
        return xx % 32
    wts = sheet(x=x)
    assert op.folds(wts, periods=(32.0, 32.0), torus=True).count == 1
    assert op.folds(wts, periods=(32.0, 32.0), torus=False).count == 2


def test_fluctuation_variance_and_mode_power_of_a_noisy_mode():
    """c(t) = a_t sin(k x) with a_t ~ N(0, v): temporal variance v/2, mode power v/2."""
    rng = np.random.default_rng(0)
    k = 2 * np.pi * 4 / 32
    v = 0.09
    snaps = [op.columnar_field(sheet(c=lambda r, c, a=a: a * np.sin(k * c)), 2)
             for a in rng.normal(0, np.sqrt(v), 400)]
    assert op.fluctuation_variance(snaps) == pytest.approx(v / 2, rel=0.15)
    assert op.mode_power(snaps, k_center=k) == pytest.approx(v / 2, rel=0.15)
    assert op.mode_power(snaps, k_center=3 * k) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError):
        op.fluctuation_variance(snaps[:1])


def test_sqrt_and_landau_onset_fits_recover_a_supercritical_threshold():
    p_star = 2.3
    p = np.linspace(0.6, 1.3, 15) * p_star
    A = np.sqrt(np.clip(0.7 * (p ** 2 - p_star ** 2), 0, None)) + 0.02  # a small flat-state floor
    sel = op.ordered_points(p, A, 1.3 * p_star)
    assert np.all(p[sel] > p_star) and sel.sum() >= 5   # the flat floor is left out
    ps, a = op.fit_sqrt_onset(p[sel], A[sel])
    assert abs(ps / p_star - 1) < 0.02 and abs(a / 0.7 - 1) < 0.1
    ps2, beta, gamma = op.fit_landau_onset(p[sel], A[sel])
    assert abs(ps2 / p_star - 1) < 0.02 and beta > 0


def test_landau_fit_recovers_a_first_order_threshold_where_the_sqrt_law_lands_low():
    # the stable buckled branch of p^2 = p*^2 + beta A^2 + gamma A^4 with beta < 0 < gamma
    p_star, beta, gamma = 2.0, -0.8, 0.5
    A = np.linspace(1.0, 2.2, 12)            # dp/dA > 0 beyond A^2 = -beta / (2 gamma) = 0.8
    p = np.sqrt(p_star ** 2 + beta * A ** 2 + gamma * A ** 4)
    ps, b, g = op.fit_landau_onset(p, A)
    assert abs(ps - p_star) < 1e-6 and abs(b - beta) < 1e-6 and abs(g - gamma) < 1e-6
    ps_sqrt, _ = op.fit_sqrt_onset(p, A)
    assert ps_sqrt < 0.97 * p_star          # the square-root law is biased low here


def test_onset_fits_reject_too_few_points():
    with pytest.raises(ValueError):
        op.fit_landau_onset(np.array([1.0, 1.1]), np.array([0.5, 0.7]))
    with pytest.raises(ValueError):
        op.ordered_points(np.ones(3), np.ones(4), 1.0)
