"""Crossing angles, OD borders and pinwheel-OD distances with analytic answers."""

import numpy as np
import pytest

from cortexsim.analysis import crossing_angles, distance_to_od_border, iso_orientation_contours, od_borders
from cortexsim.analysis.synthetic import plane_wave_od


def _ramp_field(shape, cycles_x):
    # phi = pi * m x / W (periodic in e^{2i phi}): grad phi along +x everywhere
    H, W = shape
    xx = np.mgrid[0:H, 0:W][1].astype(float)
    return np.exp(2j * np.pi * cycles_x * xx / W)


@pytest.mark.parametrize("ny,nx", [(3, 2), (0, 1), (2, 0), (1, 3)])
def test_crossing_angle_ramp_and_od_wave(ny, nx):
    H, W = 64, 64
    f = _ramp_field((H, W), 3)
    z = plane_wave_od((H, W), ny, nx, phase=0.3)
    # iso-orientation lines are normal to x; OD borders normal to (nx/W, ny/H)
    expected = np.degrees(np.arctan2(ny / H, nx / W))
    expected = min(expected, 180 - expected)
    ang = crossing_angles(f, z)
    assert ang.size > 20
    np.testing.assert_allclose(ang, expected, atol=1e-6)


def test_crossing_angle_non_periodic_ramp():
    H, W = 48, 60
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    phi = 0.05 * xx  # not periodic across the box
    z = np.cos(0.2 * (xx * np.cos(0.7) + yy * np.sin(0.7)))
    ang = crossing_angles(phi, z, periodic=False)
    np.testing.assert_allclose(np.median(ang), np.degrees(0.7), atol=0.5)


def test_od_border_distance_for_stripes():
    H, W = 64, 64
    z = plane_wave_od((H, W), 0, 4)  # borders at x = 16k + 4 and 16k + 12 (cos = 0)
    lines = od_borders(z)
    xs = np.concatenate(lines)[:, 1]
    np.testing.assert_allclose(np.mod(xs - 4, 8), 0, atol=0.05)
    pts = np.array([[10.0, 0.0], [20.0, 4.0], [30.0, 8.0], [5.0, 63.0]])  # band centre, border, centre, 1 px
    np.testing.assert_allclose(distance_to_od_border(pts, z), [4.0, 0.0, 4.0, 3.0], atol=0.05)


def test_iso_orientation_lines_of_ramp():
    f = _ramp_field((32, 64), 2)  # phi = pi*2x/64: phi = theta at x = 32 theta/pi (+ 32 k)
    contours = iso_orientation_contours(f, step_deg=45.0)
    assert [round(np.degrees(t)) for t, _ in contours] == [0, 45, 90, 135]
    for theta, lines in contours[1:]:  # theta = 0 sits on the grid edge/wrap of the ramp
        xs = np.concatenate(lines)[:, 1]
        np.testing.assert_allclose(np.mod(xs - 32 * theta / np.pi, 32), 0, atol=0.05)
