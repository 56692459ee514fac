"""The TRN corrections' ``correction_probes`` / ``probe_bar`` settings (issue 16, part 0).

On a linear stand-in plant (no MuJoCo) whose map holds the plant's exact inverse with one
DoF's row negated (the other branch of a fold of the arm's inverse), eq. [3] as published
steers that DoF the wrong way and the error grows; with probes, the series that ended above
1 px is followed by one that measures the plant's forward Jacobian one DoF at a time (each
probe moves exactly one DoF by ``probe_bar``; the measured columns equal the plant's ``B``)
and converges, no step of it larger than the trust region.  The damped inverse is checked
against its SVD form, computed independently.
"""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.robot.controllers.trn import PROBE_TRUST_BAR, damped_inverse, probe_direction
from test_robot_trn_secant_box import controller, settings


def test_the_damped_inverse_is_the_svd_filter_and_tends_to_the_pseudo_inverse():
    rng = np.random.default_rng(1)
    forward = rng.normal(size=(4, 3)) @ np.diag([30.0, 10.0, 0.5])    # one DoF near a fold
    u, s, vt = np.linalg.svd(forward, full_matrices=False)
    mu = 0.05 * s[0]
    expected = vt.T @ np.diag(s / (s ** 2 + mu ** 2)) @ u.T           # sigma / (sigma^2 + mu^2)
    np.testing.assert_allclose(damped_inverse(forward, 0.05), expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(damped_inverse(forward, 1e-9), np.linalg.pinv(forward), rtol=1e-6)
    # the weak direction's step is shrunk, not blown up: |A| stays below 1 / mu
    assert np.linalg.norm(damped_inverse(forward, 0.05), 2) <= 1.0 / (2 * mu) + 1e-12


def test_probes_point_along_the_map_step_unless_that_leaves_the_box():
    box = np.array([[-3.5, 3.5]] * 3)
    theta = np.array([0.0, 3.4, -3.4])
    sizes = probe_direction(theta, np.array([-1.0, 2.0, -0.5]), box, 0.3)
    np.testing.assert_array_equal(sizes, [-0.3, -0.3, 0.3])           # the last two turned inward


def reaches(probes, **ctrl):
    ctl, plant = controller(flip_dof=2, correction_probes=probes, backtrack=True, tolerance_px=0.3, **ctrl)
    plant.offset[:] = [6.0, -4.0, 5.0, 3.0]          # the coarse move misses by a few px
    rng = np.random.default_rng(2)
    return ctl, plant, [ctl.reach(plant, plant.B @ theta + plant.c) for theta in rng.uniform(-0.8, 0.8, (4, 3))]


def test_a_jacobian_of_the_other_branch_reaches_only_with_probes():
    _, _, without = reaches(0)
    _, plant, with_probes = reaches(1, probe_bar=0.25)
    # without: every correction made it worse, so the reach went back to its coarse move
    assert all(r.final_error_px >= r.errors_px[0] - 1e-9 and max(r.errors_px) > r.errors_px[0] for r in without)
    assert max(r.final_error_px for r in with_probes) <= 0.3
    # find the probes: three moves in a row, each changing exactly one DoF, in turn, by probe_bar
    r = with_probes[0]
    d = np.diff(np.array(r.commands), axis=0)
    starts = [i for i in range(len(d) - 2)
              if all(np.count_nonzero(np.abs(d[i + j]) > 1e-12) == 1 and abs(d[i + j][j]) == pytest.approx(0.25)
                     for j in range(3))]
    assert len(starts) == 1
    # what they measured: the plant's forward Jacobian B, column by column
    i = starts[0]
    forward = np.stack([(r.observations[i + j + 1].pixels - r.observations[i + j].pixels) / d[i + j][j]
                        for j in range(3)], axis=1)
    np.testing.assert_allclose(forward, plant.B, rtol=1e-9)
    # the steps of the measured Jacobian stay inside the trust region
    assert np.max(np.abs(d[i + 3:])) <= PROBE_TRUST_BAR + 1e-12


def test_default_and_old_files_do_not_probe():
    default = reaches(0)[2]
    ctl, plant = controller(flip_dof=2, backtrack=True, tolerance_px=0.3)
    for key in ("correction_probes", "probe_bar"):     # a file saved before the settings
        del ctl.settings["controller"][key]
    plant.offset[:] = [6.0, -4.0, 5.0, 3.0]
    rng = np.random.default_rng(2)
    old = [ctl.reach(plant, plant.B @ theta + plant.c) for theta in rng.uniform(-0.8, 0.8, (4, 3))]
    for a, b in zip(default, old):
        np.testing.assert_array_equal(np.array(a.commands), np.array(b.commands))


@pytest.mark.parametrize("field,value,needle", [
    ("correction_probes", -1, "[0, 10]"), ("correction_probes", 11, "[0, 10]"),
    ("probe_bar", 0.0, "(0, 2]"), ("probe_bar", 2.5, "(0, 2]"),
])
def test_bad_values_are_refused_naming_the_field(field, value, needle):
    with pytest.raises(ConfigError) as err:
        settings(**{field: value})
    assert f"controller.{field}" in str(err.value) and needle in str(err.value)
