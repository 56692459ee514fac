"""Pinwheel detection: known positions and charges, periodic wrap, both methods agree, density ~ pi."""

import numpy as np
import pytest

from cortexsim.analysis import (
    find_pinwheels, match_points, pinwheel_density, pinwheels_by_contours, pinwheels_by_winding,
)
from cortexsim.analysis.synthetic import bandpass_field, ring_moments, vortex_product_field

METHODS = ["contours", "winding"]


def _assert_same_points(found, expected, shape=None, tol=0.5):
    assert len(found) == len(expected), f"found {len(found)} pinwheels, expected {len(expected)}"
    idx, dist = match_points(found, expected, shape, max_dist=tol)
    assert np.all(idx >= 0), f"unmatched pinwheels, distances {dist}"
    assert np.all(dist < tol)
    np.testing.assert_array_equal(found[:, 2], expected[idx, 2])


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("conjugate", [False, True])
def test_product_field_known_zeros(method, conjugate):
    zeros = np.array([[10.3, 12.7], [15.6, 40.2], [33.1, 21.4], [45.8, 50.9], [52.2, 14.5], [28.4, 55.6]])
    charges = np.array([0.5, -0.5, 0.5, 0.5, -0.5, -0.5])
    if conjugate:  # the conjugate field has the same zeros with opposite charges
        charges = -charges
    f = vortex_product_field((64, 66), zeros, charges)
    found = find_pinwheels(f, periodic=False, method=method)
    _assert_same_points(found, np.c_[zeros, charges], tol=0.5)


def test_charge_convention_single_vortex():
    # f = (x - x0) + i (y - y0): phi turns +pi counter-clockwise in (x, y) -> +1/2
    yy, xx = np.mgrid[0:20, 0:20].astype(float)
    f = (xx - 9.3) + 1j * (yy - 8.6)
    for method in METHODS:
        pw = find_pinwheels(f, periodic=False, method=method)
        assert pw.shape == (1, 3)
        np.testing.assert_allclose(pw[0], [8.6, 9.3, 0.5], atol=1e-9)  # exact for a linear field


@pytest.mark.parametrize("method", METHODS)
def test_periodic_lattice_across_wrap_edge(method):
    # f = sin(2pi(x-x0)/W) + i sin(2pi(y-y0)/H) has zeros at x0 + {0, W/2}, y0 + {0, H/2},
    # charge sign(cos a cos b): +, -, -, +.  x0, y0 put one zero inside the wrap cell.
    H, W = 48, 40
    x0, y0 = W - 0.3, H - 0.45
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    f = np.sin(2 * np.pi * (xx - x0) / W) + 1j * np.sin(2 * np.pi * (yy - y0) / H)
    expected = []
    for dy in (0, H / 2):
        for dx in (0, W / 2):
            sign = np.cos(np.pi * (dx > 0)) * np.cos(np.pi * (dy > 0))
            expected.append(((y0 + dy) % H, (x0 + dx) % W, 0.5 * sign))
    found = find_pinwheels(f, periodic=True, method=method)
    _assert_same_points(found, np.array(expected), (H, W), tol=0.1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_methods_agree_on_random_maps(seed):
    f = bandpass_field((192, 192), 16, seed=seed)
    a, b = pinwheels_by_contours(f), pinwheels_by_winding(f)
    assert len(a) == len(b) > 300
    assert a[:, 2].sum() == 0 and b[:, 2].sum() == 0  # a torus carries no net charge
    # pinwheels closer than ~1.5 px are under-sampled pairs where the two interpolants
    # (piecewise-linear vs bilinear) may place them differently; all others must agree
    from scipy.spatial import cKDTree

    nn = cKDTree(a[:, :2], boxsize=192.0).query(a[:, :2], k=2)[0][:, 1]
    isolated = nn > 1.5
    idx, dist = match_points(a[isolated], b, (192, 192), max_dist=0.35)
    assert np.all(idx >= 0)
    np.testing.assert_array_equal(a[isolated, 2], b[idx, 2])
    assert isolated.mean() > 0.9  # ~4% of pinwheels of such maps have a partner within 1.5 px
    # even the close pairs are the same set of pinwheels, found within a pixel
    idx_all, _ = match_points(a, b, (192, 192), max_dist=1.0)
    assert np.all(idx_all >= 0)
    np.testing.assert_array_equal(a[:, 2], b[idx_all, 2])


def test_density_of_gaussian_random_maps_is_pi():
    # An isotropic complex Gaussian field has <k^2>/(4 pi) zeros per unit area (Berry &
    # Dennis 2000), so rho = n Lambda^2 = pi <k^2>/<k>^2 with Lambda = 2 pi/<k>; for a ring
    # of 10% width that is pi * 1.01.  Expected ~810 pinwheels per 256^2 map; counts of
    # such maps scatter by ~2.5% (measured over 6 seeds), so the mean of 4 seeds has
    # ~1.3% error and 5% is a ~4-sigma tolerance.
    shape, lam = (256, 256), 16.0
    mean_k, mean_k2 = ring_moments(shape, lam)
    expected_rho = np.pi * mean_k2 / mean_k ** 2
    expected_n = mean_k2 * shape[0] * shape[1] / (4 * np.pi)
    rhos, counts = [], []
    for seed in range(4):
        f = bandpass_field(shape, lam, seed=10 + seed)
        rhos.append(pinwheel_density(f))
        counts.append(len(find_pinwheels(f)))
    assert abs(np.mean(counts) / expected_n - 1) < 0.05
    assert abs(np.mean(rhos) / expected_rho - 1) < 0.05
    assert abs(np.mean(rhos) / np.pi - 1) < 0.06


def test_no_pinwheels_in_smooth_map_without_singularities():
    yy, xx = np.mgrid[0:64, 0:64].astype(float)
    phi = 0.4 * np.cos(2 * np.pi * xx / 64) * np.cos(2 * np.pi * yy / 32)
    for method in METHODS:
        assert len(find_pinwheels(phi, method=method)) == 0
