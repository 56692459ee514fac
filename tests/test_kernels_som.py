"""The BMU, Kohonen and elastic-net kernels against the numpy references of tests/reference.py."""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from cortexsim.kernels import find_bmus, make_elastic_net_kernel, make_som_kernel

PERIODS = (1.0, 0.0, 2.0)  # x periodic, y open, z periodic with period 2


@pytest.mark.parametrize("periods", [None, PERIODS])
def test_bmu_equals_numpy_argmin(arch, periods):
    rng = np.random.default_rng(0)
    w = rng.random((500, 3)).astype(np.float32)
    x = (rng.random((300, 3)) * 1.2 - 0.1).astype(np.float32)
    first, second, d2 = find_bmus(w, x, periods)
    diff = ref.periodic_diff(x[:, None, :], w[None, :, :].astype(np.float64), periods)
    dist = (diff ** 2).sum(-1)
    order = np.argsort(dist, axis=1)
    np.testing.assert_array_equal(first, order[:, 0])
    np.testing.assert_array_equal(second, order[:, 1])
    np.testing.assert_allclose(d2, dist[np.arange(len(x)), order[:, 0]], rtol=1e-5, atol=1e-6)


def test_bmu_ties_take_lowest_index(arch):
    w = np.zeros((10, 2), np.float32)  # all units equal: numpy.argmin returns 0
    first, _, _ = find_bmus(w, np.ones((4, 2), np.float32))
    assert (first == 0).all()


def _edge_case_stimuli(w, H, W, rng, n):
    """Stimuli right at units on the sheet's border and corners, so that the
    neighbourhood wraps (torus) or is clipped (plane)."""
    border = [0, W - 1, (H - 1) * W, H * W - 1] + [r * W for r in range(H)] + list(range(W))
    idx = rng.choice(border, n)
    return (w[idx] + 0.01 * rng.standard_normal((n, w.shape[1]))).astype(np.float32)


@pytest.mark.parametrize("torus", [True, False], ids=["torus", "plane"])
@pytest.mark.parametrize("mode", ["serial", "parallel"])
@pytest.mark.parametrize("periods", [(0.0, 0.0, 0.0), PERIODS], ids=["open", "periodic"])
def test_kohonen_steps_equal_numpy_eq7(arch, torus, mode, periods):
    H, W, D = 7, 9, 3
    rng = np.random.default_rng(1)
    w0 = rng.random((H * W, D)).astype(np.float32)
    w0[:, 2] *= 2
    x = _edge_case_stimuli(w0, H, W, rng, 40)
    x[:, 0] %= 1.0
    x[:, 2] %= 2.0
    sig = np.linspace(3.0, 0.8, 40).astype(np.float32)
    eps = np.linspace(0.5, 0.1, 40).astype(np.float32)
    k = make_som_kernel(H, W, D, periods, torus, mode, 4.0)
    wt = w0.copy()
    win = np.zeros(40, np.int32)
    k.train(wt, x, sig, eps, win, 0, 40)
    wr = w0.astype(np.float64)
    wins = []
    per = periods if any(periods) else None
    for t in range(40):
        wr, s = ref.kohonen_step(wr, x[t].astype(np.float64), (H, W), float(sig[t]), float(eps[t]),
                                 torus, per, truncate=4.0)
        wins.append(s)
    np.testing.assert_array_equal(win, wins)
    np.testing.assert_allclose(wt, wr, atol=2e-5)


def test_truncation_is_bounded_by_cutoff(cpu):
    """With truncate=4 the kernel differs from the untruncated eq. [9] by at most
    eps * exp(-8) * |v - w| per step."""
    H = W = 16
    rng = np.random.default_rng(2)
    w0 = rng.random((H * W, 2)).astype(np.float32)
    x = rng.random((1, 2)).astype(np.float32)
    k = make_som_kernel(H, W, 2, (0.0, 0.0), True, "serial", 4.0)
    wt = w0.copy()
    k.train(wt, x, np.array([3.0], np.float32), np.array([1.0], np.float32), np.zeros(1, np.int32), 0, 1)
    full, _ = ref.kohonen_step(w0, x[0], (H, W), 3.0, 1.0, True, None, truncate=np.inf)
    err = np.abs(wt - full).max()
    assert 0 < err <= np.exp(-8) * np.sqrt(2) + 1e-6


@pytest.mark.parametrize("torus", [True, False], ids=["torus", "plane"])
@pytest.mark.parametrize("mode", ["serial", "parallel"])
def test_elastic_net_steps_equal_numpy(arch, torus, mode):
    H, W, D = 6, 5, 3
    rng = np.random.default_rng(3)
    w0 = rng.random((H * W, D)).astype(np.float32)
    x = rng.random((12, D)).astype(np.float32)
    K = np.linspace(0.5, 0.2, 12).astype(np.float32)
    alpha = np.full(12, 0.3, np.float32)
    k = make_elastic_net_kernel(H, W, D, (0.0,) * D, torus, mode)
    wt = w0.copy()
    k.train(wt, x, K, alpha, 0.4, 0, 12)
    wr = w0.astype(np.float64)
    for t in range(12):
        wr = ref.elastic_net_step(wr, x[t].astype(np.float64), (H, W), float(K[t]), 0.3, 0.4, torus)
    np.testing.assert_allclose(wt, wr, atol=2e-5)


@pytest.mark.parametrize("mode", ["serial", "parallel"])
def test_output_dimensions_are_learned_but_not_matched(arch, mode):
    """n_match: the winner comes from the first dims only; all dims follow eq. [7]."""
    H, W, D, M = 5, 6, 4, 2
    rng = np.random.default_rng(4)
    w0 = rng.random((H * W, D)).astype(np.float32)
    x = rng.random((30, D)).astype(np.float32)
    sig = np.full(30, 1.3, np.float32)
    eps = np.full(30, 0.4, np.float32)
    k = make_som_kernel(H, W, D, (0.0,) * D, True, mode, 4.0, n_match=M)
    wt, win = w0.copy(), np.zeros(30, np.int32)
    k.train(wt, x, sig, eps, win, 0, 30)
    wr = w0.astype(np.float64)
    for t in range(30):
        wr, s = ref.kohonen_step(wr, x[t], (H, W), 1.3, 0.4, True, n_match=M)
        assert win[t] == s
    np.testing.assert_allclose(wt, wr, atol=2e-5)


@pytest.mark.parametrize("mode", ["serial", "parallel"])
def test_winner_search_on_a_sheet_of_several_argmin_levels(arch, mode):
    """70 x 70 = 4,900 units: the parallel blocked arg-min takes two levels of partial
    minima (77, then 2) and the serial one a tail outside its 8 lanes (4,900 = 8 * 612 + 4).
    Exact ties across blocks and lanes keep the lowest index, as numpy.argmin."""
    if mode == "serial" and arch != "cpu":
        pytest.skip("lavapipe stops a one-thread loop over 4,900 units x steps (65,535 iterations)")
    H = W = 70
    rng = np.random.default_rng(8)
    w0 = rng.random((H * W, 2)).astype(np.float32)
    for copy in (4899, 3001, 130, 4097):  # duplicates of unit 4096, in and beyond its block
        w0[copy] = w0[4096]
    x = rng.random((6, 2)).astype(np.float32)
    x[0] = w0[4096]  # distance 0 to 130, 3001, 4096, 4097, 4899: the winner is 130
    x[3] = w0[4096]
    sig = np.full(6, 0.5, np.float32)  # a narrow neighbourhood: the copies stay apart
    eps = np.full(6, 0.2, np.float32)
    k = make_som_kernel(H, W, 2, (1.0, 0.0), True, mode, 4.0)
    wt, win = w0.copy(), np.zeros(6, np.int32)
    k.train(wt, x, sig, eps, win, 0, 6)
    wr = w0.astype(np.float64)
    wins = []
    for t in range(6):
        wr, s = ref.kohonen_step(wr, x[t].astype(np.float64), (H, W), 0.5, 0.2, True, (1.0, 0.0),
                                 truncate=4.0)
        wins.append(s)
    assert win[0] == 130
    np.testing.assert_array_equal(win, wins)
    np.testing.assert_allclose(wt, wr, atol=2e-5)
