"""Stevens et al. (2013)'s column spacing: the fitted peak of the ring-mean spectrum.

Known answers: a plane wave of m cycles peaks in ring m; a noise-free Kaschube function gives
back its k_max.  Against theory: on Gaussian random orientation fields (a ring filter at
2 pi / Lambda_0, :mod:`cortexsim.analysis.synthetic`) the spacing is Lambda_0, and the pinwheel
density with it is the analytic n Lambda_0^2 = <k^2> Lambda_0^2 / (4 pi) (Berry & Dennis 2000),
not the spectral-mean estimator's pi <k^2> / <k>^2; for a broad ring this spacing is the longer.
"""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.analysis import column_spacing
from cortexsim.analysis.peak_fit_spacing import (
    fitted_peak, kaschube_function, peak_fit_density, peak_fit_spacing, ring_mean_spectrum,
)
from cortexsim.analysis.synthetic import bandpass_field, ring_moments
from cortexsim.errors import ConfigError


@pytest.mark.parametrize("shape,cycles", [((48, 48), 5), ((47, 47), 4), ((64, 32), 3)])
def test_a_plane_wave_of_m_cycles_along_the_shorter_side_peaks_in_ring_m(shape, cycles):
    H, W = shape
    x = np.mgrid[0:H, 0:W][1]
    wave = np.cos(2 * np.pi * cycles * x / W)          # W <= H: m cycles across the shorter side
    spectrum = ring_mean_spectrum(np.abs(np.fft.fftshift(np.fft.fft2(wave))))
    assert spectrum.size == min(H, W) // 2 + 1
    assert int(np.argmax(spectrum)) == cycles


def test_a_flat_spectrum_has_ring_means_one():
    np.testing.assert_allclose(ring_mean_spectrum(np.ones((31, 31))), 1.0)


def test_the_fit_gives_back_the_peak_of_a_noise_free_kaschube_spectrum():
    k = np.arange(0, 25, dtype=float)
    truth = kaschube_function(k, 2.0, 5.3, 1.4, 0.5, -0.01, 0.0002)
    assert fitted_peak(truth) == pytest.approx(5.3, abs=1e-4)


@pytest.mark.parametrize("rel_width", [0.1, 0.3])
def test_on_gaussian_random_fields_the_spacing_is_the_rings_and_the_density_the_analytic_one(rel_width):
    shape, lam0 = (128, 128), 10.0
    mean_k, mean_k2 = ring_moments(shape, lam0, rel_width)
    fields = [bandpass_field(shape, lam0, rel_width, seed=s) for s in range(3)]
    spacing = [peak_fit_spacing(f, periodic=True) for f in fields]
    assert np.mean(spacing) == pytest.approx(lam0, rel=0.03)
    rho = np.mean([peak_fit_density(f, periodic=True) for f in fields])
    assert rho == pytest.approx(mean_k2 * lam0 ** 2 / (4 * np.pi), rel=0.06)
    if rel_width >= 0.3:
        # the ring-integrated mean wavenumber lies above the ring's peak: the other estimator is shorter
        assert np.mean([column_spacing(f) for f in fields]) < 0.99 * np.mean(spacing)
        assert 2 * np.pi / mean_k < lam0


def test_only_the_preference_matters_and_angles_are_accepted():
    f = bandpass_field((64, 64), 9.0, 0.15, seed=4)
    phi = (np.angle(f) % (2 * np.pi)) / 2
    assert peak_fit_spacing(f, periodic=True) == pytest.approx(peak_fit_spacing(phi, periodic=True), rel=1e-9)
    assert peak_fit_spacing(0.3 * f / np.abs(f), periodic=True) == pytest.approx(
        peak_fit_spacing(f, periodic=True), rel=1e-9)


def test_bad_input_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match="8x8"):
        peak_fit_spacing(np.exp(2j * np.ones((5, 5))))
    with pytest.raises(ConfigError, match="spectrum"):
        fitted_peak(np.array([1.0, np.nan, 2.0, 3.0]))
