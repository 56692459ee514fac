"""Targets drawn with a drifted arm's gains: reachable now, identical without drift."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.robot.controllers import load_settings, make_targets

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_targets')


@pytest.fixture(scope="module")
def generator():
    settings = load_settings({
        "arm": {"preset": "softarm_3dof.toml"},
        "workspace": {"pressure_low": [-1.5, -1.5, -1.5], "pressure_high": [1.5, 1.5, 1.5]},
        "controller": {"kind": "dls"},
    })
    gen = make_targets(settings)
    yield gen
    gen.close()


def test_fresh_gains_give_the_nominal_target(generator):
    n = generator.arm.drift.gains.shape[0]
    px, pos = generator.draw(np.random.default_rng(5))
    px1, pos1 = generator.draw(np.random.default_rng(5), np.ones(n))
    assert np.array_equal(px, px1) and np.array_equal(pos, pos1)


def test_a_held_joints_drifted_pair_moves_the_target(generator):
    """Shoulder pitch is held at equal pressures: gains drifting apart tilt the whole arm."""
    n = generator.arm.drift.gains.shape[0]
    gains = np.ones(n)
    gains[2], gains[3] = 1.1, 0.9          # shoulder_pitch agonist / antagonist (DOF order)
    _, pos = generator.draw(np.random.default_rng(5))
    _, pos1 = generator.draw(np.random.default_rng(5), gains)
    assert np.linalg.norm(pos1 - pos) > 0.01          # > 1 cm for a 10 % imbalance
    # ... and the next draw without gains is the fresh arm's again (nothing leaks).
    _, pos2 = generator.draw(np.random.default_rng(5))
    assert np.array_equal(pos2, pos)


@pytest.mark.parametrize("bad", [np.ones(3), np.full(10, np.nan), np.r_[np.ones(9), 0.0]])
def test_bad_gains_are_a_config_error(generator, bad):
    with pytest.raises(ConfigError, match="gains"):
        generator.draw(np.random.default_rng(0), bad)
