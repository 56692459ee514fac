"""Neural-gas, CHL and batch neural-gas kernels against the numpy references of
tests/reference.py."""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from cortexsim.kernels.batch_neural_gas import batch_neural_gas_epoch
from cortexsim.kernels.neural_gas import make_neural_gas_kernel
from cortexsim.kernels.select import ranks_needed


def run_kernel(mode, w0, x, lam, eps, life, tol, chl, select="auto"):
    import taichi as ti

    n, d = w0.shape
    K = ranks_needed(lam, tol, n)
    kern = make_neural_gas_kernel(n, d, (0.0,) * d, mode, int(K.max()), chl, select)
    w = ti.ndarray(ti.f32, (n, d))
    w.from_numpy(w0)
    schedule = np.stack([1.0 / lam, eps, life], 1).astype(np.float32)
    k_and_winners = np.zeros((len(x), 3), np.int32)
    k_and_winners[:, 0] = K
    age = None
    if chl:
        age = ti.ndarray(ti.i32, (n, n))
        age.from_numpy(np.zeros((n, n), np.int32))
    kw_nd = ti.ndarray(ti.i32, k_and_winners.shape)
    kw_nd.from_numpy(k_and_winners)
    kern.train(w, x, schedule, kw_nd, age, 0, len(x))
    return w.to_numpy(), (age.to_numpy() - 1 if chl else None), kw_nd.to_numpy()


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
    ref_w, ref_age = ref.neural_gas_chl(w0, x, lam, eps, life, 1e-4)
    for mode in _modes(arch):
        w, age, k_and_winners = run_kernel(mode, w0, x, lam, eps, life, 1e-4, True)
        np.testing.assert_allclose(w, ref_w, atol=2e-5, err_msg=mode)
        np.testing.assert_array_equal(age, ref_age, err_msg=mode)
        assert np.all(k_and_winners[:, 1] != k_and_winners[:, 2])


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
    ref_w, ref_age = ref.neural_gas_chl(w0, x, lam, eps, life, 1e-4)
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
    schedule = np.stack([1.0 / lam, eps, np.ones_like(lam)], 1).astype(np.float32)
    out = []
    for t in range(len(x)):
        w = ti.ndarray(ti.f32, (n, d))
        w.from_numpy(w0)
        k_and_winners = ti.ndarray(ti.i32, (1, 3))
        k_and_winners.from_numpy(np.array([[K[t], 0, 0]], np.int32))
        kern.train(w, x[t:t + 1], schedule[t:t + 1], k_and_winners, None, 0, 1)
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
        expected = ref.neural_gas_one_step(w0, x[t], lam[t], eps[t], 1e-4)
        np.testing.assert_allclose(got[t], expected, atol=1e-6, err_msg=f"{select} step {t}")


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
    by_insertion = _one_step_each(arch, w0, x, lam, eps, "insert")
    for select in ("auto", "quick"):
        np.testing.assert_array_equal(_one_step_each(arch, w0, x, lam, eps, select), by_insertion)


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
    np.testing.assert_array_equal(chl, induced_delaunay_edges(w0, x))
    dt = {tuple(e) for e in delaunay_edges(w0)}
    assert {tuple(e) for e in chl} <= dt
    assert len(chl) > 0.7 * len(dt) and Delaunay(w0).simplices.shape[1] == 3


def test_batch_epoch_equals_numpy(cpu):
    rng = np.random.default_rng(4)
    w = rng.random((20, 3)).astype(np.float32)
    x = rng.random((500, 3)).astype(np.float32)
    lam = 2.0
    np.testing.assert_allclose(batch_neural_gas_epoch(w, x, lam, chunk=128),
                               ref.batch_neural_gas_epoch(w, x, lam, 1e-4), atol=1e-5)


@pytest.mark.parametrize("n_units, dim, n_samples, lam, chunk", [
    (20, 3, 500, 2.0, 128),     # several chunks, none a multiple of the 64-sample block
    (150, 2, 2000, 20.0, 1000),  # K = N: every unit ranked by every sample
    (40, 5, 777, 0.3, 8192),     # K = 3, one chunk with a partial last block
])
def test_batch_epoch_equals_numpy_on_each_arch(arch, n_units, dim, n_samples, lam, chunk):
    rng = np.random.default_rng(4)
    w = rng.random((n_units, dim)).astype(np.float32)
    x = rng.random((n_samples, dim)).astype(np.float32)
    np.testing.assert_allclose(batch_neural_gas_epoch(w, x, lam, chunk=chunk),
                               ref.batch_neural_gas_epoch(w, x, lam, 1e-4), atol=1e-5)


def test_batch_epoch_unranked_units_keep_their_weights(arch):
    rng = np.random.default_rng(8)
    w = rng.random((10, 2)).astype(np.float32)
    w[3] = 100.0  # never among any sample's K = 2 nearest (lambda 0.1)
    x = rng.random((300, 2)).astype(np.float32)
    out = batch_neural_gas_epoch(w, x, 0.1)
    np.testing.assert_array_equal(out[3], w[3])
    keep = np.arange(10) != 3
    np.testing.assert_allclose(out[keep], ref.batch_neural_gas_epoch(w[keep], x, 0.1, 1e-4), atol=1e-5)


def batch_fit(w, x, lams):
    for lam in lams:
        w = batch_neural_gas_epoch(w, x, lam)
    return w


def batch_fit_data():
    rng = np.random.default_rng(11)
    # 20,000 samples: three 8192-row chunks, 128 blocks each, spread over all threads
    w = rng.random((30, 3)).astype(np.float32)
    return w, rng.random((20000, 3)).astype(np.float32), list(np.geomspace(8.0, 0.2, 5))


def test_batch_fit_is_bit_reproducible(arch):
    """The same batch fit twice gives the same bits (no float atomics: module docstring)."""
    from cortexsim.models.neural_gas import NeuralGas

    w, x, lams = batch_fit_data()
    np.testing.assert_array_equal(batch_fit(w, x, lams), batch_fit(w, x, lams))
    kw = dict(algorithm="batch", n_epochs=6, lam=(5.0, 0.05), random_state=3)
    a = NeuralGas(25, **kw).fit(x[:5000]).cluster_centers_
    b = NeuralGas(25, **kw).fit(x[:5000]).cluster_centers_
    np.testing.assert_array_equal(a, b)


_THREADS_SCRIPT = """
import sys
import numpy as np
import taichi as ti
n = int(sys.argv[1])
ti.init(arch=ti.cpu, default_fp=ti.f32, log_level=ti.WARN, offline_cache=True,
        **({{"cpu_max_num_threads": n}} if n else {{}}))
sys.path.insert(0, {tests!r})
from test_ng_kernels import batch_fit, batch_fit_data
np.save(sys.argv[2], batch_fit(*batch_fit_data()))
"""


def test_batch_fit_is_bit_identical_for_any_cpu_thread_count(tmp_path):
    """One CPU thread, the default (one per core) and an oversubscribed 6: same bits."""
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "fit.py"
    script.write_text(_THREADS_SCRIPT.format(tests=str(Path(__file__).parent)))
    out = {}
    for n in (1, 0, 6):
        dest = tmp_path / f"w{n}.npy"
        subprocess.run([sys.executable, str(script), str(n), str(dest)], check=True,
                       capture_output=True, timeout=300)
        out[n] = np.load(dest)
    np.testing.assert_array_equal(out[0], out[1])
    np.testing.assert_array_equal(out[6], out[1])
    w, x, lams = batch_fit_data()  # and it is the batch fit, not a no-op
    assert np.abs(out[1] - w).max() > 0.05
