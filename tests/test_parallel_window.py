"""The SOM's parallel mode restricted to the truncation window (kernels/parallel_online.py)
gives bit for bit the loop over all units (planes and tori, both lattices, neighbourhoods of
either support), with the sheet wrapping onto itself early and one unit late."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.kernels.blocks import blocked_levels, make_blocks, make_scan_argmin
from cortexsim.kernels.parallel_online import ParallelOnlineKernel
from cortexsim.kernels.sheet_lattice import make_lattice, make_neighborhood, support_radius
from cortexsim.kernels.som_metrics import make_metric


def _kernel(h, w, torus, lattice, neighborhood, windowed, dim=3):
    ops = make_blocks((0.0,) * dim)
    sheet = make_lattice(h, w, torus, lattice)
    scan = make_scan_argmin(make_metric((0.0,) * dim, "euclidean"))
    return ParallelOnlineKernel(h * w, dim, dim, ops, scan, sheet.d2, make_neighborhood(neighborhood),
                                support_radius(neighborhood, 3.0), unroll=8,
                                sheet=sheet if windowed else None)


def _run(kern, w0, x, sigma, eps):
    import taichi as ti

    w = ti.ndarray(ti.f32, w0.shape)
    w.from_numpy(w0)
    win = ti.ndarray(ti.i32, (len(x),))
    kern.train(w, x, sigma, eps, win, 0, len(x))
    return w.to_numpy(), win.to_numpy()


@pytest.mark.parametrize("h, w, torus, lattice, neighborhood", [
    pytest.param(9, 13, False, "rectangular", "gaussian", marks=pytest.mark.slow),  # each compiles ~7 s
    (8, 10, True, "hexagonal", "bubble"),
    pytest.param(30, 36, True, "rectangular", "gaussian", marks=pytest.mark.slow),
    pytest.param(30, 36, False, "hexagonal", "mexican_hat", marks=pytest.mark.slow),
])
def test_window_equals_all_units(arch, h, w, torus, lattice, neighborhood):
    rng = np.random.default_rng(7)
    T = 61  # not a multiple of the unroll: the last launch has idle steps
    w0 = rng.random((h * w, 3)).astype(np.float32)
    x = rng.random((T, 3)).astype(np.float32)
    sigma = np.geomspace(max(h, w), 0.4, T).astype(np.float32)  # whole sheet (wrapping) down to one unit
    eps = np.geomspace(0.5, 0.05, T).astype(np.float32)
    full = _kernel(h, w, torus, lattice, neighborhood, windowed=False)
    windowed = _kernel(h, w, torus, lattice, neighborhood, windowed=True)
    assert windowed.windowed and not full.windowed
    assert windowed.tasks_per_step == len(blocked_levels(h * w)) + 2
    wf, sf = _run(full, w0, x, sigma, eps)
    ww, sw = _run(windowed, w0, x, sigma, eps)
    np.testing.assert_array_equal(sw, sf)
    np.testing.assert_array_equal(ww, wf)
    assert not np.array_equal(wf, w0)
