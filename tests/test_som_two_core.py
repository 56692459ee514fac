"""The two-thread online SOM (kernel_mode="dual") equals the serial kernel bit for bit.

Winners of every step and the final weights are compared with the serial
kernel of :mod:`cortexsim.kernels.som` on the same stimuli and schedules:
both threads working, one thread alone from the start (no partner), and a
hand-over in the middle of a launch (forced by waits counted as slow at once).
"""

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.kernels.two_core import WAIT_SPINS
from device_arrays import run_kernel
from thread_paths import thread_paths

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('som_two_core')

ti = pytest.importorskip("taichi")




def _run(kernel, w0, x, sigma, eps, chunks):
    return run_kernel(kernel, w0, x, sigma, eps, chunks)


def _problem(h, w, d, steps, seed, periods):
    rng = np.random.default_rng(seed)
    x = rng.random((steps, d)).astype(np.float32)
    for k, p in enumerate(periods):
        if p:
            x[:, k] *= p
    t = np.arange(steps) / steps
    s_i = max(h, w) / 4.0
    sigma = (s_i * (0.8 / s_i) ** t).astype(np.float32)
    eps = (0.5 * 0.02 ** t).astype(np.float32)
    w0 = rng.random((h * w, d)).astype(np.float32)
    # a few exact ties: duplicated prototypes in both halves test the lower-index rule
    w0[h * w - 3] = w0[2]
    return w0, x, sigma, eps


CASES = [
    # (H, W, D, periods, torus, n_match); the plane runs with -m slow (each case compiles two kernels)
    pytest.param((16, 20, 3, (0.0, 0.0, 0.0), False, None), id="plane", marks=pytest.mark.slow),
    # odd rows: unequal halves; periodic inputs; output dims
    pytest.param((13, 12, 4, (1.0, 1.0, 0.0, 0.0), True, 3), id="torus-periodic-nmatch"),
]


@pytest.mark.parametrize("case", CASES)
def test_two_threads_equal_serial_bit_for_bit(cpu, case):
    from cortexsim.kernels.som import make_som_kernel

    h, w, d, periods, torus, n_match = case
    w0, x, sigma, eps = _problem(h, w, d, 3000, 1, periods)
    serial = make_som_kernel(h, w, d, periods, torus, "serial", n_match=n_match)
    # the two threads on the column copy (a large sheet's kernel), the reference on the weights
    dual = make_som_kernel(h, w, d, periods, torus, "dual", n_match=n_match, columns=True)
    assert not serial.columns and dual.columns
    chunks = [(0, 1000), (1000, 1001), (1001, 3000)]  # several launches, one of a single step
    ws, wins = _run(serial, w0, x, sigma, eps, chunks)
    two = dual._two_core
    for name in thread_paths(two):
        wd, wind = _run(dual, w0, x, sigma, eps, chunks)
        np.testing.assert_array_equal(wind, wins, err_msg=name)
        np.testing.assert_array_equal(wd, ws, err_msg=name)
        if name == "alone":
            assert two.last_launch()["alone_from"] == 0


def test_model_dual_mode_equals_serial(cpu):
    import cortexsim

    x = np.random.default_rng(3).random((2500, 3)).astype(np.float32)
    kw = dict(shape=(16, 20), sigma=(4.0, 0.8), epsilon=(0.5, 0.01), n_steps=2500, topology="plane",
              random_state=4, arch="cpu")
    a = cortexsim.SOM(kernel_mode="serial", **kw).fit(x)
    b = cortexsim.SOM(kernel_mode="dual", **kw).fit(x)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    np.testing.assert_array_equal(a.labels_, b.labels_)


@pytest.mark.parametrize("make", [
    lambda c: c.SOM(shape=(8, 8), lattice="hexagonal", kernel_mode="dual", n_steps=10, arch="cpu"),
    lambda c: c.SOM(shape=(8, 8), algorithm="batch", kernel_mode="dual", arch="cpu"),
    lambda c: c.TopologyRepresentingNetwork(n_units=16, kernel_mode="dual", n_steps=10, arch="cpu"),
], ids=["hexagonal", "batch", "trn"])
def test_dual_mode_elsewhere_is_a_config_error(cpu, make):
    import cortexsim

    x = np.random.default_rng(0).random((20, 2)).astype(np.float32)
    with pytest.raises(ConfigError) as err:
        make(cortexsim).fit(x)
    assert err.value.field == "kernel_mode"


def test_elastic_net_dual_mode_matches_serial(cpu):
    """Two threads sum the soft-assignment normaliser in two parts (z_0 + z_1): float32
    rounding apart from the serial kernel, and the one-thread fallback (which sums it in
    one pass) float32 rounding apart from the two-thread path: which of the two a launch
    takes depends on the machine's load, so both are compared with a tolerance."""
    import cortexsim

    x = np.random.default_rng(5).random((400, 2)).astype(np.float32)
    kw = dict(shape=(15, 12), k_width=(0.2, 0.05), alpha=(0.5, 0.1), beta=0.2, n_steps=400, topology="torus",
              random_state=6, arch="cpu")
    a = cortexsim.ElasticNet(kernel_mode="serial", **kw).fit(x)
    b = cortexsim.ElasticNet(kernel_mode="dual", **kw).fit(x)
    np.testing.assert_allclose(b.weights_, a.weights_, rtol=0, atol=2e-5)
    two = b._kernel._two_core
    two.wait_spins = 0  # one thread alone
    c = cortexsim.ElasticNet(kernel_mode="dual", **kw).fit(x)
    assert c._kernel._two_core.last_launch()["alone_from"] == 0
    np.testing.assert_allclose(c.weights_, a.weights_, rtol=0, atol=2e-5)
    np.testing.assert_allclose(c.weights_, b.weights_, rtol=0, atol=2e-5)
    two.wait_spins = WAIT_SPINS


@pytest.mark.parametrize("torus", [True, pytest.param(False, marks=pytest.mark.slow)], ids=["torus", "plane"])
def test_dual_kernels_equal_numpy_rules(cpu, torus):
    """Independent of the serial kernels: the numpy rules of tests/reference.py."""
    import reference as ref

    from cortexsim.kernels.elastic_net import make_elastic_net_kernel
    from cortexsim.kernels.som import make_som_kernel

    H, W, D = 7, 9, 3
    rng = np.random.default_rng(7)
    w0 = rng.random((H * W, D)).astype(np.float32)
    x = rng.random((40, D)).astype(np.float32)
    sig = np.linspace(3.0, 0.8, 40).astype(np.float32)
    eps = np.linspace(0.5, 0.1, 40).astype(np.float32)
    wt, win = w0.copy(), np.zeros(40, np.int32)
    make_som_kernel(H, W, D, (0.0,) * D, torus, "dual", 4.0).train(wt, x, sig, eps, win, 0, 40)
    wr, wins = w0.astype(np.float64), []
    for t in range(40):
        wr, s = ref.kohonen_step(wr, x[t].astype(np.float64), (H, W), float(sig[t]), float(eps[t]), torus,
                                 None, truncate=4.0)
        wins.append(s)
    np.testing.assert_array_equal(win, wins)
    np.testing.assert_allclose(wt, wr, atol=2e-5)

    K = np.linspace(0.5, 0.2, 12).astype(np.float32)
    alpha = np.full(12, 0.3, np.float32)
    wt = w0.copy()
    make_elastic_net_kernel(H, W, D, (0.0,) * D, torus, "dual").train(wt, x[:12], K, alpha, 0.4, 0, 12)
    wr = w0.astype(np.float64)
    for t in range(12):
        wr = ref.elastic_net_step(wr, x[t].astype(np.float64), (H, W), float(K[t]), 0.3, 0.4, torus)
    np.testing.assert_allclose(wt, wr, atol=2e-5)
