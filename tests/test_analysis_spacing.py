"""Column spacing from the spectrum and from wavelets, on maps of known wavelength."""

import numpy as np
import pytest

from cortexsim.analysis import column_spacing, local_column_spacing, od_spacing, peak_wavelength
from cortexsim.analysis.synthetic import bandpass_field, bandpass_od, plane_wave_od
from cortexsim.errors import ConfigError


@pytest.mark.parametrize("lam", [8.0, 16.0, 24.0])
def test_spectral_spacing_of_bandpass_noise(lam):
    f = bandpass_field((256, 256), lam, seed=3)
    assert abs(column_spacing(f) / lam - 1) < 0.05
    assert abs(peak_wavelength(f) / lam - 1) < 0.05


def test_local_wavelet_spacing_of_bandpass_noise():
    f = bandpass_field((128, 128), 16.0, seed=4)
    local = local_column_spacing(f)
    assert local.shape == f.shape
    assert abs(np.median(local) / 16.0 - 1) < 0.05


def test_od_spacing_plane_wave_and_noise():
    z = plane_wave_od((96, 96), 0, 4)  # period 96/4 = 24 px along x
    assert abs(od_spacing(z) / 24.0 - 1) < 1e-6  # a single mode: exact
    assert abs(np.median(local_column_spacing(z)) / 24.0 - 1) < 0.05
    zn = bandpass_od((192, 192), 20.0, seed=5)
    assert abs(od_spacing(zn) / 20.0 - 1) < 0.05


def test_angles_accepted_like_the_field():
    f = bandpass_field((128, 128), 16.0, seed=6)
    phi = np.mod(np.angle(f) / 2, np.pi)
    # angles alone drop q: exp(2i phi) has power-law tails from the pinwheels, which
    # the ring-restricted mean wavenumber must ignore
    assert abs(column_spacing(phi) / 16.0 - 1) < 0.05


def test_non_periodic_crop():
    big = bandpass_field((256, 256), 16.0, seed=7)
    crop = big[40:168, 60:188]
    with pytest.raises(ConfigError, match="periodic"):
        column_spacing(crop, periodic=True)
    assert abs(column_spacing(crop, periodic=False) / 16.0 - 1) < 0.06
