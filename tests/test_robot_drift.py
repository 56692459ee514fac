"""The muscles' gain drift: the bounded OU wander, the optional monotone ageing, and its state."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.robot.drift import AGING_FLOOR, GainDrift


def _run(drift: GainDrift, seconds: float, dt: float = 1.0) -> np.ndarray:
    out = []
    for t in np.arange(dt, seconds + dt / 2, dt):
        drift.advance(t)
        out.append(drift.gains.copy())
    return np.array(out)


def test_ageing_multiplies_the_same_wander():
    """Switching the ageing on leaves the wander's random stream as it was."""
    plain = GainDrift(6, 0.05, 100.0, 0.1)
    aged = GainDrift(6, 0.05, 100.0, 0.1, aging_rate=0.5, aging_spread=0.5)
    plain.reset(np.random.default_rng(4))
    aged.reset(np.random.default_rng(4), np.random.default_rng(9))
    g_plain, g_aged = _run(plain, 600.0), _run(aged, 600.0)
    assert np.array_equal(plain.wander, aged.wander)
    assert np.allclose(g_aged[-1], g_plain[-1] * aged.aging_factor(600.0 - 0.1), rtol=1e-12)
    assert np.all(aged.rates > 0) and np.ptp(aged.rates) > 0      # each muscle at its own speed


def test_ageing_is_monotone_and_grows_without_bound_until_the_floor():
    d = GainDrift(8, 0.0, 100.0, 1.0, aging_rate=0.4, aging_spread=0.5)
    d.reset(np.random.default_rng(0), np.random.default_rng(1))
    g = _run(d, 3 * 3600.0, dt=60.0)
    assert np.all(np.diff(g, axis=0) <= 0)                       # never recovers
    # After one hour each muscle has lost its own rate (no wander here); g[59] is t = 3600 s.
    assert np.allclose(g[59], 1.0 - d.rates)                      # t = 3600 s
    assert np.isclose(np.mean(1.0 - g[59]), np.mean(d.rates), rtol=1e-3)
    assert g.min() >= AGING_FLOOR


def test_the_ou_wander_stays_bounded_while_ageing_is_off():
    d = GainDrift(200, 0.03, 50.0, 0.5)
    d.reset(np.random.default_rng(2))
    g = _run(d, 2000.0, dt=10.0)
    assert np.all(d.rates == 0)
    # 40 correlation times: the spread is the stationary std, not a growing random walk.
    assert 0.02 < np.std(g[-1]) < 0.04 and abs(np.mean(g[-1]) - 1.0) < 0.01


def test_state_round_trip_continues_the_random_stream():
    a = GainDrift(4, 0.05, 30.0, 0.1, aging_rate=1.0)
    a.reset(np.random.default_rng(3), np.random.default_rng(5))
    _run(a, 20.0)
    b = GainDrift(4, 0.05, 30.0, 0.1, aging_rate=1.0)
    b.reset(np.random.default_rng(99), np.random.default_rng(98))
    b.set_state(a.get_state())
    assert np.array_equal(_run(a, 50.0)[-1], _run(b, 50.0)[-1])


def test_ageing_settings_are_validated_and_reach_the_arm():
    from cortexsim.robot.arm import SoftArm
    from cortexsim.robot.controllers import load_settings

    base = {"arm": {"preset": "softarm_3dof.toml"},
            "workspace": {"pressure_low": [-1.0] * 3, "pressure_high": [1.0] * 3},
            "controller": {"kind": "dls"}}
    with pytest.raises(ConfigError, match="aging_rate"):
        load_settings({**base, "arm": {**base["arm"], "aging_rate": -0.1}})
    s = load_settings({**base, "arm": {**base["arm"], "aging_rate": 0.3, "aging_spread": 0.2}})
    assert s["arm_preset"]["drift"]["aging_rate"] == 0.3
    arm = SoftArm(s["arm_preset"])
    arm.reset(1)
    rates = arm.drift.rates.copy()
    assert np.all(rates > 0) and np.isclose(rates.mean(), 0.3, rtol=0.3)
    arm.reset(1)
    assert np.array_equal(arm.drift.rates, rates)                 # seeded
    off = SoftArm(load_settings(base)["arm_preset"])
    assert np.all(off.drift.rates == 0)
    arm.close()
    off.close()
