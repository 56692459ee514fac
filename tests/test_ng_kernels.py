"""Neural-gas and CHL kernels against plain numpy written from the equations."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.kernels.neural_gas import (batch_neural_gas_epoch, make_neural_gas_kernel,
                                          ranks_needed)


def numpy_ng_chl(w, x, lam, eps, life, tol):
    """Reference: full stable argsort, Delta w_i = eps exp(-k_i/lam) (v - w_i) for k_i < K;
    CHL: join the two nearest, age the winner's edges, drop those older than life."""
    w = np.asarray(w, np.float64).copy()
    n = w.shape[0]
    age = np.full((n, n), -1)  # -1: no edge
    for t in range(len(x)):
        order = np.argsort(((x[t] - w) ** 2).sum(1), kind="stable")
        k = np.arange(n)
        h = eps[t] * np.exp(-k / lam[t])
        h[k >= ranks_needed([lam[t]], tol, n)[0]] = 0.0
        i0, i1 = order[0], order[1]
        w[order] += h[:, None] * (x[t] - w[order])
        age[i0, i1] = age[i1, i0] = 0
        has = age[i0] >= 0
        age[i0, has] += 1
        age[has, i0] = age[i0, has]
        old = has & (age[i0] > life[t])
        age[i0, old] = age[old, i0] = -1
    return w, age


def run_kernel(mode, w0, x, lam, eps, life, tol, chl, select="auto"):
    import taichi as ti

    n, d = w0.shape
    K = ranks_needed(lam, tol, n)
    kern = make_neural_gas_kernel(n, d, (0.0,) * d, mode, int(K.max()), chl, select)
    w = ti.ndarray(ti.f32, (n, d))
    w.from_numpy(w0)
    pf = np.stack([1.0 / lam, eps, life], 1).astype(np.float32)
    pi = np.zeros((len(x), 3), np.int32)
    pi[:, 0] = K
    age = None
    if chl:
        age = ti.ndarray(ti.i32, (n, n))
        age.from_numpy(np.zeros((n, n), np.int32))
    pi_nd = ti.ndarray(ti.i32, pi.shape)
    pi_nd.from_numpy(pi)
    kern.train(w, x, pf, pi_nd, age, 0, len(x))
    return w.to_numpy(), (age.to_numpy() - 1 if chl else None), pi_nd.to_numpy()


def _modes(arch):
    # lavapipe (Mesa's software Vulkan) stops any shader loop after 65,535
    # iterations, so the one-thread serial mode is tested on the CPU only.
    return ["serial", "parallel"] if arch == "cpu" else ["parallel"]


@pytest.mark.parametrize("n_units", [7, 150])
def test_rank_update_and_chl_equal_numpy(arch, n_units):
    rng = np.random.default_rng(1)
    T = 120
    w0 = rng.random((n_units, 3)).astype(np.float32)
    x = rng.random((T, 3)).astype(np.float32)
    lam = np.geomspace(10.0, 0.3, T)
    eps = np.geomspace(0.5, 0.05, T)
    life = np.full(T, 6.0)
    ref_w, ref_age = numpy_ng_chl(w0, x, lam, eps, life, 1e-4)
    for mode in _modes(arch):
        w, age, pi = run_kernel(mode, w0, x, lam, eps, life, 1e-4, True)
        np.testing.assert_allclose(w, ref_w, atol=2e-5, err_msg=mode)
        np.testing.assert_array_equal(age, ref_age, err_msg=mode)
        assert np.all(pi[:, 1] != pi[:, 2])


SELECTS = ("auto", "insert", "quick")


@pytest.mark.parametrize("n_units", [7, 150])
def test_serial_selections_equal_numpy_up_to_k_equal_n(arch, n_units):
    """Both serial selection paths (insertion; threshold + partial quicksort) and the
    hybrid, for K from 2 up to N (lambda 50 -> 0.05), against numpy's stable order."""
    rng = np.random.default_rng(5)
    # lavapipe counts a shader loop's iterations over the whole (one-thread) run and
    # stops it at 65,535: 60 steps of N = 150 already exceed that, 30 do not
    T = 90 if arch == "cpu" else 30
    w0 = rng.random((n_units, 3)).astype(np.float32)
    x = rng.random((T, 3)).astype(np.float32)
    lam = np.geomspace(50.0, 0.05, T)
    assert ranks_needed(lam, 1e-4, n_units).max() == n_units
    eps = np.geomspace(0.5, 0.05, T)
    life = np.full(T, 6.0)
    ref_w, ref_age = numpy_ng_chl(w0, x, lam, eps, life, 1e-4)
    for select in SELECTS:
        w, age, _ = run_kernel("serial", w0, x, lam, eps, life, 1e-4, True, select)
        np.testing.assert_allclose(w, ref_w, atol=2e-5, err_msg=select)
        np.testing.assert_array_equal(age, ref_age, err_msg=select)


def _one_step_each(arch, w0, x, lam, eps, select):
    """Every stimulus applied to the same w0 (one step each): exact ties stay ties."""
    import taichi as ti

    n, d = w0.shape
    K = ranks_needed(lam, 1e-4, n)
    kern = make_neural_gas_kernel(n, d, (0.0,) * d, "serial", int(K.max()), False, select)
    pf = np.stack([1.0 / lam, eps, np.ones_like(lam)], 1).astype(np.float32)
    out = []
    for t in range(len(x)):
        w = ti.ndarray(ti.f32, (n, d))
        w.from_numpy(w0)
        pi = ti.ndarray(ti.i32, (1, 3))
        pi.from_numpy(np.array([[K[t], 0, 0]], np.int32))
        kern.train(w, x[t:t + 1], pf[t:t + 1], pi, None, 0, 1)
        out.append(w.to_numpy())
    return np.stack(out)


@pytest.mark.parametrize("select", SELECTS)
def test_serial_selection_exact_ties_keep_lower_index_first(arch, select):
    """Units on an integer grid, duplicated, and stimuli on the grid and half-way:
    many exactly equal distances, which must rank by unit index (stable argsort)."""
    rng = np.random.default_rng(6)
    grid = rng.integers(0, 4, (60, 3))
    w0 = np.concatenate([grid, grid[:20], grid[5:15]]).astype(np.float32)  # 90 units
    rng.shuffle(w0)
    x = (rng.integers(0, 7, (24, 3)) / 2.0).astype(np.float32)
    lam = np.geomspace(20.0, 0.5, len(x))  # K from 90 (= N) down to 5
    eps = np.full(len(x), 0.5)
    got = _one_step_each(arch, w0, x, lam, eps, select)
    for t in range(len(x)):
        dist = ((x[t] - w0.astype(np.float64)) ** 2).sum(1)
        order = np.argsort(dist, kind="stable")
        K = ranks_needed([lam[t]], 1e-4, len(w0))[0]
        h = np.zeros(len(w0))
        h[order[:K]] = eps[t] * np.exp(-np.arange(K) / lam[t])
        ref = w0 + h[:, None].astype(np.float32) * (x[t] - w0)
        np.testing.assert_allclose(got[t], ref, atol=1e-6, err_msg=f"{select} step {t}")


def test_serial_quick_selection_when_the_sample_estimate_is_too_low(arch):
    """Every 8th unit (the sample of the threshold estimate) near the stimulus, the
    rest far: fewer than K units lie within the estimate, so all become candidates."""
    rng = np.random.default_rng(7)
    n = 160
    w0 = (5.0 + rng.random((n, 2))).astype(np.float32)
    w0[::8] = 0.1 * rng.random((n // 8, 2))
    x = (0.1 * rng.random((6, 2))).astype(np.float32)
    lam = np.full(len(x), 4.0)  # K = 37 > the 20 near units
    eps = np.full(len(x), 0.5)
    ref = _one_step_each(arch, w0, x, lam, eps, "insert")
    for select in ("auto", "quick"):
        np.testing.assert_array_equal(_one_step_each(arch, w0, x, lam, eps, select), ref)


def test_rank_cutoff_bounds_the_neglected_update():
    n = 1000
    for lam in (0.01, 0.5, 3.0, 10.0, 50.0):
        k = int(ranks_needed([lam], 1e-4, n)[0])
        assert 2 <= k <= n
        if k < n:  # every left-out rank k' >= k has exp(-k'/lam) < tol ...
            assert np.exp(-k / lam) < 1e-4
        if 2 < k < n:  # ... and K is the smallest such (unless the floor of 2 for CHL binds)
            assert np.exp(-(k - 1) / lam) >= 1e-4
    assert ranks_needed([1e6], 1e-4, n)[0] == n


def test_fixed_units_chl_edges_are_induced_delaunay_subset_of_delaunay(arch):
    """eps -> 0 keeps the units fixed: CHL then joins exactly the (nearest, second
    nearest) pairs of the samples, a subset of scipy's Delaunay edges."""
    from scipy.spatial import Delaunay

    from cortexsim.graph import delaunay_edges, induced_delaunay_edges

    rng = np.random.default_rng(3)
    w0 = rng.random((40, 2)).astype(np.float32)
    x = rng.random((1500, 2)).astype(np.float32)
    T = len(x)
    lam, eps, life = np.full(T, 0.01), np.full(T, 1e-30), np.full(T, 1e9)
    mode = "parallel" if arch != "cpu" else "serial"
    w, age, _ = run_kernel(mode, w0, x, lam, eps, life, 1e-4, True)
    np.testing.assert_array_equal(w, w0)
    chl = np.argwhere(np.triu(age >= 0, 1))
    ref = induced_delaunay_edges(w0, x)
    np.testing.assert_array_equal(chl, ref)
    dt = {tuple(e) for e in delaunay_edges(w0)}
    assert {tuple(e) for e in chl} <= dt
    assert len(chl) > 0.7 * len(dt) and Delaunay(w0).simplices.shape[1] == 3


def test_batch_epoch_equals_numpy(cpu):
    rng = np.random.default_rng(4)
    w = rng.random((20, 3)).astype(np.float32)
    x = rng.random((500, 3)).astype(np.float32)
    lam = 2.0
    ranks = np.argsort(np.argsort(((x[:, None] - w[None]) ** 2).sum(2), axis=1, kind="stable"), axis=1)
    h = np.exp(-ranks / lam) * (ranks < ranks_needed([lam], 1e-4, 20)[0])
    ref = (h.T @ x) / h.sum(0)[:, None]
    np.testing.assert_allclose(batch_neural_gas_epoch(w, x, lam, chunk=128), ref, atol=1e-5)
