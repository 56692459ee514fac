"""analyse_map / compare_with_biology, maps_from_weights, and refusal of bad input."""

import json

import numpy as np
import pytest

from cortexsim.analysis import (
    analyse_map, column_spacing, compare_with_biology, find_pinwheels, maps_from_weights, pinwheel_density,
    scalar_stats,
)
from cortexsim.analysis.synthetic import bandpass_field, bandpass_od
from cortexsim.errors import ConfigError

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('analysis_stats')


@pytest.fixture(scope="module")
def maps():
    return bandpass_field((96, 96), 16.0, seed=21), bandpass_od((96, 96), 19.2, seed=22)


def test_analyse_map_is_json_and_consistent(maps):
    f, od = maps
    st = analyse_map(f, od, pixel_size_mm=0.05)
    json.dumps(st)  # must not raise: only plain Python types
    pw = find_pinwheels(f)
    assert st["pinwheels"]["count"] == len(pw)
    assert st["pinwheels"]["methods_agree"] is True
    assert st["pinwheels"]["density_per_mm2"] == pytest.approx(len(pw) / (96 * 96 * 0.05 ** 2))
    assert st["pinwheels"]["density_per_hypercolumn"] == pytest.approx(pinwheel_density(f))
    assert st["orientation_spacing"]["spectral_px"] == pytest.approx(column_spacing(f))
    assert st["od"]["od_or_wavelength_ratio"] == pytest.approx(1.2, rel=0.08)
    assert 0 < st["crossing_angles"]["mean_deg"] < 90
    assert sum(st["crossing_angles"]["fraction"]) == pytest.approx(1.0)
    flat = scalar_stats(st)
    assert flat["pinwheels.count"] == len(pw)
    assert all(not isinstance(v, (list, dict)) for v in flat.values())


def test_compare_with_biology_rows(maps):
    f, od = maps
    st = analyse_map(f, od)
    rows = {r["measure"]: r for r in compare_with_biology(st)}
    rho = rows["pinwheel_density_per_hypercolumn"]
    assert rho["reference"] == pytest.approx(np.pi)
    assert "Kaschube" in rho["source"]
    assert rho["difference"] == pytest.approx(st["pinwheels"]["density_per_hypercolumn"] - np.pi)
    assert rows["od_or_wavelength_ratio"]["reference"] == pytest.approx(1.2)
    assert "Obermayer" in rows["od_or_wavelength_ratio"]["source"]
    # without OD, the OD measures are undefined, never a number
    rows_no_od = {r["measure"]: r for r in compare_with_biology(analyse_map(f))}
    assert rows_no_od["od_or_wavelength_ratio"]["model"] is None
    assert rows_no_od["crossing_angle_mean_deg"]["difference"] is None


def test_maps_from_weights_round_trip():
    rng = np.random.default_rng(0)
    w = rng.standard_normal((6, 8, 5))
    field, od = maps_from_weights(w)
    np.testing.assert_array_equal(field.real, w[..., 2])
    np.testing.assert_array_equal(field.imag, w[..., 3])
    np.testing.assert_array_equal(od, w[..., 4])
    with pytest.raises(ConfigError):
        maps_from_weights(w[..., :3])


def test_nan_is_refused(maps):
    f = maps[0].copy()
    f[5, 7] = np.nan
    for call in (find_pinwheels, column_spacing, pinwheel_density, analyse_map):
        with pytest.raises(ConfigError, match="NaN"):
            call(f)
    with pytest.raises(ConfigError, match="NaN"):
        analyse_map(maps[0], np.where(np.arange(96)[:, None] == 3, np.nan, maps[1]))


@pytest.mark.parametrize("flat", [np.full((32, 32), 0.7), np.full((32, 32), 2 + 1j)])
def test_constant_map_is_refused(flat):
    with pytest.raises(ConfigError, match="no structure"):
        find_pinwheels(flat)
    with pytest.raises(ConfigError, match="no structure"):
        analyse_map(flat)


def test_non_periodic_map_as_periodic_is_refused():
    crop = bandpass_field((192, 192), 16.0, seed=23)[20:84, 30:94]
    with pytest.raises(ConfigError, match="periodic=False"):
        find_pinwheels(crop, periodic=True)
    with pytest.raises(ConfigError, match="periodic"):
        analyse_map(crop, periodic=True)
    st = analyse_map(crop, periodic=False)
    assert st["pinwheels"]["count"] > 0


def test_white_noise_spacing_undefined():
    rng = np.random.default_rng(1)
    noise = rng.standard_normal((64, 64)) + 1j * rng.standard_normal((64, 64))
    with pytest.raises(ConfigError, match="no dominant wavelength"):
        column_spacing(noise)
    st = analyse_map(noise)
    assert st["orientation_spacing"]["spectral_px"] is None and "reason" in st["orientation_spacing"]
    assert st["pinwheels"]["density_per_hypercolumn"] is None and "reason" in st["pinwheels"]


def test_retinotopy_regularity_of_regular_and_folded_maps(maps):
    from cortexsim.analysis import retinotopy_regularity

    yy, xx = np.mgrid[0:32, 0:32].astype(float)
    regular = retinotopy_regularity(2 * xx, 2 * yy)
    assert regular["magnification_mean"] == pytest.approx(4.0)
    assert regular["magnification_cv"] == pytest.approx(0.0, abs=1e-12)
    assert regular["anisotropy_median"] == pytest.approx(1.0)
    assert regular["fold_fraction"] == 0.0
    folded = retinotopy_regularity(np.where(xx < 8, -xx, xx - 16), yy)  # mirrored strip
    assert folded["fold_fraction"] == pytest.approx(7 / 32, abs=0.04)
    y96, x96 = np.mgrid[0:96, 0:96].astype(float)
    st = analyse_map(maps[0], retinotopy=(0.5 * x96, 0.5 * y96))
    assert st["retinotopy"]["magnification_mean"] == pytest.approx(0.25)
