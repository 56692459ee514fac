"""Linear zones, fractures, saddle points on maps where they are known."""

import numpy as np

from cortexsim.analysis import match_points, orientation_critical_points, zone_masks, zone_statistics


def test_linear_ramp_is_all_linear_zone():
    xx = np.mgrid[0:64, 0:64][1].astype(float)
    f = np.exp(2j * np.pi * 4 * xx / 64)  # Lambda = 16 px
    st = zone_statistics(f, spacing=16.0)
    assert st["linear_zone_fraction"] == 1.0
    assert st["fracture_fraction"] == 0.0 and st["n_fractures"] == 0
    assert st["n_saddle_points"] == 0 and st["n_extrema"] == 0


def test_two_fracture_lines():
    H, W = 64, 64
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    step = 0.5 * (np.tanh((xx - 16.2) / 0.7) - np.tanh((xx - 48.2) / 0.7))
    phi = 0.1 * np.sin(2 * np.pi * yy / H) + (np.pi / 2) * step
    f = np.exp(2j * phi)
    masks = zone_masks(f, spacing=16.0)
    cols = np.nonzero(masks["fracture"].any(axis=0))[0]
    assert np.all(np.minimum(np.abs(cols - 16.2), np.abs(cols - 48.2)) < 3)
    assert masks["fracture"][:, 16].all() and masks["fracture"][:, 48].all()
    assert zone_statistics(f, spacing=16.0)["n_fractures"] == 2


def test_saddles_and_extrema_of_cosine_pattern():
    # phi = a cos(u) cos(v): extrema where sin u = sin v = 0, saddles where cos u = cos v = 0
    H = W = 64
    n, x0, y0 = 2, 0.37, 0.61
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    u, v = 2 * np.pi * n * (xx - x0) / W, 2 * np.pi * n * (yy - y0) / H
    f = np.exp(2j * 0.3 * np.cos(u) * np.cos(v))
    crit = orientation_critical_points(f, spacing=32.0)
    period = W / n
    ext = [(y0 + j * period / 2, x0 + i * period / 2, 1.0) for i in range(2 * n) for j in range(2 * n)]
    sad = [(y0 + period / 4 + j * period / 2, x0 + period / 4 + i * period / 2, -1.0)
           for i in range(2 * n) for j in range(2 * n)]
    expected = np.array(ext + sad)
    assert len(crit) == len(expected)
    idx, dist = match_points(crit, expected, (H, W), max_dist=0.5)
    assert np.all(idx >= 0)
    np.testing.assert_array_equal(crit[:, 2], expected[idx, 2])
