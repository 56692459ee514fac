"""Search-ahead blocks of the online SOM (kernels/som_candidates.py) equal ordinary steps bit for bit.

The reference is the same kernel with blocks switched off (``recheck_share =
0``: every step a full winner search, the code the numpy rules of
tests/test_kernels_som.py check).  Blocks are forced from the first step
(``recheck_share`` huge: every block re-checks nearly the whole sheet, parts
are rescanned, the moved list is long) and left to the default plan (blocks
only late, on a sheet of MIN_UNITS units).  Duplicated prototypes give exact
ties within and across parts; launches end inside what would be a block and
start again, so the block counter carries over launches.
"""

import numpy as np
import pytest

from cortexsim.kernels.som_candidates import MIN_UNITS, RECHECK_SHARE
from device_arrays import run_kernel
from thread_paths import thread_paths

pytestmark = pytest.mark.xdist_group('som_two_core')  # the same kernels as test_som_two_core

FORCED = 1e9  # every block length qualifies: blocks from the first step
# many launches, one of a single step, most ending inside a block of 8; short ones, because on
# lavapipe a one-thread loop stops after 65,535 iterations (as in test_kernels_som)
CHUNKS = [(0, 37), (37, 38)] + [(t, min(t + 50, 2000)) for t in range(38, 2000, 50)]


def _problem(h, w, d, steps, seed, periods, s_i):
    rng = np.random.default_rng(seed)
    scale = np.where(np.asarray(periods) > 0, periods, 1.0)  # periodic dimensions span their period
    x = (rng.random((steps, d)) * scale).astype(np.float32)
    t = np.arange(steps) / steps
    sigma = (s_i * (0.8 / s_i) ** t).astype(np.float32)
    eps = (0.5 * 0.02 ** t).astype(np.float32)
    w0 = (rng.random((h * w, d)) * scale).astype(np.float32)
    # exact ties: a prototype duplicated in another part, and a neighbour in the same part
    w0[h * w - 3] = w0[2]
    w0[5] = w0[4]
    return w0, x, sigma, eps


def _run(kernel, w0, x, sigma, eps, chunks=CHUNKS):
    return run_kernel(kernel, w0, x, sigma, eps, chunks)


def _with_share(kernel, share, *args):
    old = kernel.recheck_share
    kernel.recheck_share = share
    try:
        return _run(kernel, *args)
    finally:
        kernel.recheck_share = old


def test_small_sheets_take_ordinary_steps_and_large_ones_blocks():
    from cortexsim.kernels.som_candidates import recheck_share

    assert recheck_share(MIN_UNITS - 1) == 0.0
    assert recheck_share(MIN_UNITS) == RECHECK_SHARE


CASES = [
    # (H, W, D, periods, torus, n_match)
    pytest.param((13, 12, 4, (1.0, 1.0, 0.0, 0.0), True, 3), id="torus-periodic-nmatch"),
    pytest.param((9, 23, 3, (0.0, 0.0, 0.0), False, None), id="plane-odd"),
]


@pytest.mark.parametrize("case", CASES)
def test_forced_blocks_equal_ordinary_steps(arch, case):
    from cortexsim.kernels.som import make_som_kernel

    h, w, d, periods, torus, n_match = case
    w0, x, sigma, eps = _problem(h, w, d, 2000, 1, periods, max(h, w) / 4.0)
    # blocks on the column copy (a large sheet's kernel) against ordinary steps on the weights
    # themselves (a small sheet's): both choices at once
    k = make_som_kernel(h, w, d, periods, torus, "serial", n_match=n_match, search_ahead=True, columns=True)
    plain = make_som_kernel(h, w, d, periods, torus, "serial", n_match=n_match)
    assert not plain.search_ahead and not plain.columns
    ws, wins = _run(plain, w0, x, sigma, eps)
    before = k.blocks_run()
    wb, winb = _with_share(k, FORCED, w0, x, sigma, eps)
    assert k.blocks_run() - before >= 200  # blocks did run (6 of 8 steps in most launches)
    np.testing.assert_array_equal(winb, wins)
    np.testing.assert_array_equal(wb, ws)


def test_default_plan_on_a_large_sheet_equals_ordinary_steps(cpu):
    from cortexsim.kernels.som import make_som_kernel

    h, w, d = 64, 64, 5
    w0, x, sigma, eps = _problem(h, w, d, 3000, 2, (0.0,) * d, 8.0)
    k = make_som_kernel(h, w, d, (0.0,) * d, False, "serial")
    assert k.search_ahead
    ws, wins = _with_share(k, 0.0, w0, x, sigma, eps, [(0, 3000)])
    before = k.blocks_run()
    wb, winb = _run(k, w0, x, sigma, eps, [(0, 1500), (1500, 3000)])
    assert k.blocks_run() > before  # the late steps ran in blocks
    np.testing.assert_array_equal(winb, wins)
    np.testing.assert_array_equal(wb, ws)


def test_two_threads_with_blocks_equal_ordinary_steps(cpu):
    """Both threads searching halves of the parts, one alone from the start, and a
    hand-over in the middle of a launch: all equal the serial kernel's ordinary steps."""
    from cortexsim.kernels.som import make_som_kernel

    h, w, d, periods, torus, n_match = 13, 12, 4, (1.0, 1.0, 0.0, 0.0), True, 3
    w0, x, sigma, eps = _problem(h, w, d, 2000, 3, periods, 3.0)
    serial = make_som_kernel(h, w, d, periods, torus, "serial", n_match=n_match)
    ws, wins = _with_share(serial, 0.0, w0, x, sigma, eps)
    two = make_som_kernel(h, w, d, periods, torus, "dual", n_match=n_match, search_ahead=True,
                          columns=True)._two_core
    # 1.0: ordinary (two-thread) steps early, blocks late (sigma < 0.94); FORCED: blocks throughout
    for share in (1.0, FORCED):
        for name in thread_paths(two):
            before = two.blocks_run()
            wd, wind = _with_share(two, share, w0, x, sigma, eps)
            assert two.blocks_run() > before, f"{name}, share {share}: no block ran"
            np.testing.assert_array_equal(wind, wins, err_msg=f"{name}, share {share}")
            np.testing.assert_array_equal(wd, ws, err_msg=f"{name}, share {share}")
