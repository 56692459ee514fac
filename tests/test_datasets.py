"""cortexsim.datasets: Mackey-Glass integration order, delay-embedding indices, Lorenz and Henon."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.datasets import delay_embed, henon, lorenz, mackey_glass
from cortexsim.errors import ConfigError


def test_mackey_glass_is_fourth_order_against_a_fine_step():
    # 200 time units from the constant history, against a step of 0.01
    fine = mackey_glass(200, step=0.01, discard=0)
    err = {h: np.abs(mackey_glass(200, step=h, discard=0) - fine).max() for h in (0.5, 0.25, 0.1)}
    # halving the step divides the error by ~2^4 = 16 (a linear delay interpolant would give ~4)
    assert 10 < err[0.5] / err[0.25] < 25, err
    assert err[0.1] < 1e-8, err


def test_mackey_glass_attractor_statistics_and_seeds():
    x = mackey_glass(3000)
    # the tau = 17 attractor: x in about [0.4, 1.35], standard deviation ~0.23 (Moody & Darken 1989)
    assert 0.35 < x.min() < 0.5 and 1.25 < x.max() < 1.4
    assert 0.20 < x.std() < 0.25
    np.testing.assert_array_equal(mackey_glass(50, seed=3), mackey_glass(50, seed=3))
    assert np.abs(mackey_glass(50, seed=3) - mackey_glass(50, seed=4)).max() > 1e-3


def test_mackey_glass_sample_spacing_matches_the_grid():
    # one sample every 2 time units is every other sample of a 1-unit series (both start at t = discard)
    np.testing.assert_allclose(mackey_glass(50, sample_every=2.0, discard=10), mackey_glass(100, discard=10)[::2],
                               rtol=0, atol=1e-14)


@pytest.mark.parametrize("kw", [{"step": 0.3}, {"tau": -1.0}, {"n": 0}])
def test_mackey_glass_refuses_bad_parameters(kw):
    with pytest.raises(ConfigError):
        mackey_glass(**{"n": 10, **kw})


def test_delay_embed_indices_are_exact():
    t = np.arange(200.0)  # x(t) = t: every entry names its own index
    X, y, times = delay_embed(t, dim=4, lag=6, horizon=85, return_times=True)
    assert X.shape == (200 - 85 - 18, 4)
    np.testing.assert_array_equal(times, np.arange(18, 115))
    np.testing.assert_array_equal(X, np.stack([times, times - 6, times - 12, times - 18], axis=1))
    np.testing.assert_array_equal(y, times + 85)
    # two channels: all channels at t, then at t - lag
    two = np.stack([t, -t], axis=1)
    X2, y2 = delay_embed(two, dim=2, lag=3, horizon=1)
    np.testing.assert_array_equal(X2[0], [3, -3, 0, 0])
    np.testing.assert_array_equal(y2[0], [4, -4])


def test_delay_embed_refuses_a_short_series():
    with pytest.raises(ConfigError, match="series"):
        delay_embed(np.zeros(100))  # needs more than 18 + 85 samples


def test_henon_iterates_obey_the_map():
    p = henon(500, seed=1)
    np.testing.assert_allclose(p[1:, 0], 1 - 1.4 * p[:-1, 0] ** 2 + p[:-1, 1], atol=1e-12)
    np.testing.assert_allclose(p[1:, 1], 0.3 * p[:-1, 0], atol=1e-12)
    assert np.abs(p).max() < 1.5  # on the attractor


def test_lorenz_agrees_with_scipy():
    from scipy.integrate import solve_ivp

    ours = lorenz(40, sample_every=0.05, step=0.001, discard=0)

    def rate(_t, s):
        return [10 * (s[1] - s[0]), s[0] * (28 - s[2]) - s[1], s[0] * s[1] - 8 / 3 * s[2]]

    ref = solve_ivp(rate, (0, 2.0), [1.0, 1.0, 1.0], t_eval=0.05 * np.arange(1, 41), rtol=1e-11, atol=1e-11).y.T
    np.testing.assert_allclose(ours, ref, atol=1e-6)
