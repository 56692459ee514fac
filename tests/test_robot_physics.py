"""SoftArm physics: McKibben law, pull-only muscles, stiffness, hysteresis, determinism."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.robot import CommandError, SoftArm
from cortexsim.robot.characteristics import pressure_sweep
from cortexsim.robot.muscles import McKibbenMuscle, mckibben_force, mckibben_force_linear, pair_stiffness
from cortexsim.robot.scene import (DEFAULT_PRESET, DOF_NAMES, THREE_DOF_PRESET, joint_muscles, load_preset,
                         muscles_xml)

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_physics')


@pytest.fixture(scope="module")
def preset():
    return load_preset(DEFAULT_PRESET)


def _variant(preset, **changes):
    p = copy.deepcopy(preset)
    for dotted, value in changes.items():
        section, key = dotted.split("__")
        p[section][key] = value
    return p


def _random_state(arm: SoftArm, rng: np.random.Generator) -> np.ndarray:
    """Random joint angles within limits and random steady muscle pressures; returns (5, 2) bar."""
    arm.set_joint_angles([rng.uniform(lo, hi) for lo, hi in arm.joint_ranges()], forward=False)
    low, high = arm.pressure_range
    pressures = rng.uniform(low, high, (len(DOF_NAMES), 2))
    pressures[0, 0] = 0.0  # include an unpressurised muscle
    arm.set_muscle_pressures(pressures)  # and recompute the forces
    return pressures


def test_chou_hannaford_reference_values():
    # D0 = 4 cm, theta = 35 deg at L0: F = pi D0^2 P / 4 (3 cos^2 35 - 1), by hand 1.2730 kN/bar... per bar:
    m = McKibbenMuscle(0.04, 0.25, np.radians(35.0))
    expected_per_bar = np.pi * 0.04**2 / 4 * (3 * np.cos(np.radians(35.0)) ** 2 - 1) * 1e5
    assert mckibben_force(m, 1.0, 0.25) == pytest.approx(expected_per_bar, rel=1e-12)
    assert mckibben_force(m, 2.0, 0.25) == pytest.approx(2 * expected_per_bar, rel=1e-12)
    # Zero force at maximal contraction cos^2 = 1/3, never negative beyond it.
    assert mckibben_force(m, 3.0, m.min_length) == pytest.approx(0.0, abs=1e-9)
    assert mckibben_force(m, 3.0, 0.8 * m.min_length) == 0.0
    # The tangent agrees at L0 and to first order near it.
    assert mckibben_force_linear(m, 3.0, 0.25) == pytest.approx(mckibben_force(m, 3.0, 0.25))
    assert mckibben_force_linear(m, 3.0, 0.2501) == pytest.approx(mckibben_force(m, 3.0, 0.2501), rel=1e-6)


@pytest.mark.parametrize("law", ["exact", "linear"])
def test_simulated_muscle_force_is_the_mckibben_law(preset, law):
    arm = SoftArm(_variant(preset, muscle__law=law, drift__enabled=False))
    pairs = joint_muscles(arm.preset)
    law_fn = mckibben_force if law == "exact" else mckibben_force_linear
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(20):
        pressures = _random_state(arm, rng)
        tension, length = arm.muscle_tensions(), arm.muscle_lengths()
        for k, name in enumerate(DOF_NAMES):
            expected = law_fn(pairs[name].muscle, pressures[k], length[k])
            np.testing.assert_allclose(tension[k], expected, rtol=1e-9, atol=1e-6)
            worst = max(worst, float(np.max(np.abs(tension[k] - expected))))
    assert worst < 1e-6


def test_no_muscle_pushes(preset):
    arm = SoftArm(preset)
    rng = np.random.default_rng(4)
    for _ in range(10):
        _random_state(arm, rng)
        assert np.all(arm.data.actuator_force <= 0.0)  # MuJoCo: negative = pulling the tendon
    low, high = arm.pressure_range
    for _ in range(10):
        arm.command(rng.uniform(low, high, 5), rng.uniform(-2 * high, 2 * high, 5))
        for _ in range(25):
            arm.step(0.01)
            assert np.all(arm.data.actuator_force <= 0.0)
            assert np.all(arm.muscle_tensions() >= 0.0)


def _stiffness(preset, dof: str, mean: float, torque: float = 0.4) -> float:
    arm = SoftArm(_variant(preset, hysteresis__enabled=False, drift__enabled=False))
    k = DOF_NAMES.index(dof)
    means = np.full(5, 3.0)
    means[k] = mean
    arm.command(means, np.zeros(5))
    angles = []
    for sign in (1.0, -1.0):
        arm.set_external_torque(dof, sign * torque)
        arm.settle(max_time=20.0, tolerance=1e-5)
        arm.step(12.0)  # let the creep finish
        angles.append(arm.encoder_angles()[k])
    return 2 * torque / (angles[0] - angles[1])


def test_stiffness_grows_with_mean_pressure(preset):
    k1 = _stiffness(preset, "elbow", 1.0)
    k3 = _stiffness(preset, "elbow", 3.0)
    pair = joint_muscles(preset)["elbow"]
    assert k3 > 2.0 * k1 > 0
    # and matches K = 2 r^2 A c1 p_mean within the effect of gravity and the exact law
    assert k3 == pytest.approx(pair_stiffness(pair.muscle, pair.sprocket_radius, 3.0), rel=0.25)


HYSTERESIS_MIN_LOOP_RAD = 0.08  # 4.6 deg; the default preset's loop is ~0.15 rad


def test_slow_sweep_shows_hysteresis_loop(preset):
    arm = SoftArm(_variant(preset, drift__enabled=False))
    sweep = pressure_sweep(arm, "elbow", amplitude=2.0, increment=0.25, dwell=1.0, cycles=1)
    assert sweep.loop_width() > HYSTERESIS_MIN_LOOP_RAD


def test_loop_closes_without_hysteresis(preset):
    arm = SoftArm(_variant(preset, hysteresis__enabled=False, drift__enabled=False,
                           pressure_dynamics__creep=False))
    sweep = pressure_sweep(arm, "elbow", amplitude=2.0, increment=0.25, dwell=1.0, cycles=1)
    assert sweep.loop_width() < 0.015  # only the pressure lag remains
    # With creep on what remains is a lag: it shrinks as the sweep slows down.
    widths = []
    for dwell in (0.5, 2.0):
        arm = SoftArm(_variant(preset, hysteresis__enabled=False, drift__enabled=False))
        widths.append(pressure_sweep(arm, "elbow", 2.0, 0.25, dwell, cycles=1).loop_width())
    assert widths[1] < 0.5 * widths[0]


def test_relaxation_is_slow_with_creep(preset):
    from cortexsim.robot.characteristics import step_response
    arm = SoftArm(_variant(preset, hysteresis__enabled=False, drift__enabled=False))
    t, q = step_response(arm, "elbow", 1.0, duration=15.0)
    q0, q_end = q[t < 0][-1], q[-1]
    frac_at_1s = (q[np.searchsorted(t, 1.0)] - q0) / (q_end - q0)
    assert 0.6 < frac_at_1s < 0.95  # fast pressure lag done, creep still going


def _trajectory(preset, seed: int) -> np.ndarray:
    arm = SoftArm(preset)
    arm.reset(seed)
    rng = np.random.default_rng(123)
    out = []
    for _ in range(4):
        arm.command(rng.uniform(1, 5, 5), rng.uniform(-2, 2, 5))
        arm.step(0.5)
        out.append(np.concatenate([arm.data.qpos, arm.data.act, arm.drift.gains]))
    return np.array(out)


def test_same_seed_same_trajectory_bit_for_bit(preset):
    p = _variant(preset, drift__update_period=0.05, drift__time_constant=20.0)  # make drift visible quickly
    a, b, c = _trajectory(p, 7), _trajectory(p, 7), _trajectory(p, 8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_command_validation(preset):
    arm = SoftArm(preset)
    with pytest.raises(CommandError, match="need 5 values"):
        arm.command([3.0] * 4, [0.0] * 4)
    with pytest.raises(CommandError, match="finite"):
        arm.command([3.0] * 5, [0.0, np.nan, 0, 0, 0])
    low, high = arm.pressure_range
    clipped = arm.command([5.5] * 5, [3.0] * 5)
    assert clipped.max() == high and clipped.min() == pytest.approx(4.0)


def test_three_dof_preset_is_fixed_compliance():
    arm = SoftArm(THREE_DOF_PRESET)
    assert arm.driven_joints == ("shoulder_yaw", "elbow", "wrist")
    assert arm.driven_encoder_angles().shape == (3,)
    before = arm.muscle_pressures().copy()
    arm.command(None, [0.5, -0.5, 0.2])
    arm.settle(3.0)
    p = arm.muscle_pressures()
    np.testing.assert_allclose(p.mean(axis=1), 3.0, atol=1e-6)  # means stay fixed
    np.testing.assert_allclose(p[[1, 4]], before[[1, 4]], atol=1e-9)  # undriven DoFs held
    with pytest.raises(CommandError, match="fixed compliance"):
        arm.command([2.0, 2.0, 2.0], [0, 0, 0])


def test_preset_errors_name_the_field(preset, tmp_path):
    text = DEFAULT_PRESET.read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("[muscle]", "[muscle]\ncolour = 1"))
    (tmp_path / "softarm.xml").write_text((DEFAULT_PRESET.parent / "softarm.xml").read_text())
    with pytest.raises(ConfigError, match=r"muscle\.colour: unknown key"):
        load_preset(bad)
    bad.write_text(text.replace("creep_fraction = 0.15", "creep_fraction = 1.5"))
    with pytest.raises(ConfigError, match=r"pressure_dynamics\.creep_fraction"):
        load_preset(bad)
    bad.write_text(text.replace("pressure_range = [0.0, 6.0]", "pressure_range = [4.0, 6.0]"))
    with pytest.raises(ConfigError, match=r"joints\.shoulder_yaw\.mean_pressure"):
        load_preset(bad)
    p = copy.deepcopy(preset)
    p["joints"]["elbow"]["sprocket_radius"] = 0.2
    with pytest.raises(ConfigError, match=r"joints\.elbow\.sprocket_radius"):
        SoftArm(p)


def test_shipped_muscles_xml_matches_default_preset(preset):
    shipped = (DEFAULT_PRESET.parent / "softarm" / "muscles.xml").read_text()
    assert shipped == muscles_xml(preset)
    m = mujoco.MjModel.from_xml_path(str(DEFAULT_PRESET.parent / "softarm.xml"))
    assert m.nu == 4 * len(DOF_NAMES) and m.ntendon == 2 * len(DOF_NAMES)
    assert np.all(m.actuator_gainprm[:, 0] <= 0)  # pull only, also standalone
