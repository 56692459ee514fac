"""The two-thread neural gas (kernel_mode="dual") equals the serial kernel bit for bit.

Winners, second winners and weights are compared with the serial kernel of
:mod:`cortexsim.kernels.neural_gas` on the same stimuli and schedules (lambda
annealed so that the early steps take the serial large-K path and the later
ones the two threads): both threads working, one thread alone from the start,
and a hand-over in the middle of a launch.
"""

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from device_arrays import device_array
from thread_paths import thread_paths

pytestmark = pytest.mark.xdist_group('ng_two_core')

ti = pytest.importorskip("taichi")




def _problem(n_units, dim, steps, seed, periods, tol=1e-4):
    from cortexsim.kernels.neural_gas import max_ranks, ranks_needed

    rng = np.random.default_rng(seed)
    x = rng.random((steps, dim)).astype(np.float32)
    for k, p in enumerate(periods):
        if p:
            x[:, k] *= p
    t = np.arange(steps) / steps
    lam = 40.0 * (0.5 / 40.0) ** t
    schedule = np.stack([1.0 / lam, 0.5 * 0.01 ** t, np.zeros(steps)], axis=1).astype(np.float32)
    kw = np.zeros((steps, 3), np.int32)
    kw[:, 0] = ranks_needed(lam, tol, n_units)
    w0 = rng.random((n_units, dim)).astype(np.float32)
    # exact ties across the halves and within one: the lower index must rank first
    w0[n_units - 3] = w0[2]
    w0[n_units - 5] = w0[n_units - 4]
    return w0, x, schedule, kw, max_ranks(40.0, tol, n_units)


def _run(kernel, w0, x, schedule, kw, chunks):
    w, xs, sch, k = device_array(w0), device_array(x), device_array(schedule), device_array(kw, ti.i32)
    for t0, t1 in chunks:
        kernel.train(w, xs, sch, k, None, t0, t1)
    return w.to_numpy(), k.to_numpy()


@pytest.mark.parametrize("n_units, dim, periods", [(301, 3, (0.0, 0.0, 0.0)), pytest.param(200, 2, (1.0, 0.0), marks=pytest.mark.slow)],
                         ids=["odd-N", "periodic"])
def test_two_threads_equal_serial_bit_for_bit(cpu, n_units, dim, periods):
    from cortexsim.kernels.neural_gas import make_neural_gas_kernel

    w0, x, schedule, kw, k_max = _problem(n_units, dim, 2500, 1, periods)
    serial = make_neural_gas_kernel(n_units, dim, periods, "serial", k_max)
    dual = make_neural_gas_kernel(n_units, dim, periods, "dual", k_max)
    two = dual._two_core
    flags = two.dual_steps(kw[:, 0])
    assert flags.any() and not flags.all()   # both paths run
    chunks = [(0, 900), (900, 901), (901, 2500)]
    ws, ks = _run(serial, w0, x, schedule, kw, chunks)
    for name in thread_paths(two):
        wd, kd = _run(dual, w0, x, schedule, kw, chunks)
        np.testing.assert_array_equal(kd, ks, err_msg=name)
        np.testing.assert_array_equal(wd, ws, err_msg=name)
        if name == "alone":
            assert two.last_launch()["alone_from"] == 0


def test_model_dual_mode_equals_serial_and_trn_refuses_it(cpu):
    import cortexsim

    x = np.random.default_rng(3).random((3000, 2)).astype(np.float32)
    kw = dict(n_units=200, n_steps=3000, random_state=4, arch="cpu")
    a = cortexsim.NeuralGas(kernel_mode="serial", **kw).fit(x)
    b = cortexsim.NeuralGas(kernel_mode="dual", **kw).fit(x)
    assert b.kernel_mode_ == "dual"
    np.testing.assert_array_equal(a.cluster_centers_, b.cluster_centers_)
    with pytest.raises(ConfigError) as err:
        cortexsim.TopologyRepresentingNetwork(n_units=16, kernel_mode="dual", n_steps=10, arch="cpu").fit(x)
    assert err.value.field == "kernel_mode"
