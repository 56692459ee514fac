"""The batch SOM's fast paths (issue 20, item 3): the sample-tiled winner search and the
factorised rectangular-Gaussian smoothing, each against an independent numpy batch SOM."""

from __future__ import annotations

import numpy as np
import pytest

import cortexsim
from cortexsim.kernels.som_batch import make_batch_som_kernel, tile_size
from cortexsim.models.lattice import lattice_sq_distance


def device(a):
    import taichi as ti

    d = ti.ndarray(ti.f32, shape=a.shape)
    d.from_numpy(np.ascontiguousarray(a, np.float32))
    return d


def check_winners(x, w, got):
    """``got`` is numpy's float64 arg-min, except in near ties (within float32 rounding of the
    distance), where either unit is a right answer of a float32 search."""
    d = ((x[:, None, :].astype(np.float64) - w[None].astype(np.float64)) ** 2).sum(-1)
    want = np.argmin(d, axis=1)
    best = d[np.arange(len(x)), want]
    off = got != want
    assert off.mean() < 0.005
    np.testing.assert_allclose(d[np.arange(len(x)), got][off], best[off], rtol=1e-5, atol=1e-7)


def ref_epoch(w, x, sg, shape, torus, truncate=4.0, s=None):
    """Kohonen's batch rule in float64: winners (lowest index on ties; or the given ones),
    then the Gaussian-weighted mean over units within truncate * sigma (a disc on the lattice)."""
    n = shape[0] * shape[1]
    if s is None:
        d = ((x[:, None, :].astype(np.float64) - w[None].astype(np.float64)) ** 2).sum(-1)
        s = np.argmin(d, axis=1)
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    D2 = lattice_sq_distance(shape, "rectangular", torus, a, b)
    H = np.exp(-D2[:, s] / (2 * sg * sg)) * (D2[:, s] <= (truncate * sg) ** 2)
    den = H.sum(1)
    return s, np.where(den[:, None] > 1e-12, H @ x / np.where(den > 0, den, 1)[:, None], w)


@pytest.mark.parametrize("dim,n", [(5, 8 * 37 + 3), (20, 4 * 25 + 1),
                                   pytest.param(70, 33, marks=pytest.mark.slow)])  # slow: compiles 40 s
def test_tiled_winner_search_is_numpys_argmin_with_ties(cpu, dim, n):
    """Every tile size (8, 4 and 1 samples per thread), a ragged last tile, and exact ties
    (duplicated units) that must go to the lowest index."""
    rng = np.random.default_rng(0)
    w = rng.random((60, dim)).astype(np.float32)
    w[41] = w[7]  # exact twins: the winner must be 7
    w[50] = w[23]
    x = rng.random((n, dim)).astype(np.float32)
    x[::5] = w[41]  # samples sitting exactly on a twin
    x[1::5] = w[50] + 1e-3
    k = make_batch_som_kernel(6, 10, dim, (0.0,) * dim, False, "rectangular", "gaussian", "euclidean")
    got = k.winners(device(w), device(x))
    want = np.argmin(((x[:, None, :].astype(np.float64) - w[None]) ** 2).sum(-1), axis=1)
    assert tile_size(dim, gpu=False) in (8, 4, 1)
    np.testing.assert_array_equal(got, want)
    assert (got[::5] == 7).all()


@pytest.mark.parametrize("shape,torus,sg", [((9, 11), False, 2.3),
                                            pytest.param((9, 11), True, 1.7, marks=pytest.mark.slow),
                                            ((8, 6), True, 3.0), ((12, 12), False, 0.6)])
def test_factorised_gaussian_epoch_matches_the_numpy_batch_rule(arch, shape, torus, sg):
    """The rectangular Gaussian's row-factorised disc, on the plane and the torus, also where the
    reach wraps round the whole torus (sigma 3 on 8 x 6) and where it is below one unit; on a
    GPU (CORTEXSIM_TEST_ARCHS=vulkan) the winner search takes one sample per thread."""
    rng = np.random.default_rng(1)
    n = shape[0] * shape[1]
    x = rng.random((700, 3)).astype(np.float32)
    w0 = rng.random((n, 3)).astype(np.float32)
    k = make_batch_som_kernel(*shape, 3, (0.0,) * 3, torus, "rectangular", "gaussian", "euclidean", 4.0)
    assert k.factorised
    wd = device(w0)
    win = k.epoch(wd, x, device(x), sg)
    s, want = ref_epoch(w0, x, sg, shape, torus)
    np.testing.assert_array_equal(win, s)
    np.testing.assert_allclose(wd.to_numpy(), want, atol=2e-6)


def test_every_epoch_of_a_fit_is_the_numpy_batch_rule_and_labels_are_predict(cpu):
    """A whole fit, epoch by epoch: each epoch is numpy's batch rule applied to the weights the
    previous epoch left (rounding differences are not carried from epoch to epoch)."""
    rng = np.random.default_rng(2)
    X = rng.random((1500, 4)).astype(np.float32)
    kw = dict(shape=(8, 10), topology="plane", algorithm="batch", n_epochs=1, sigma=3.0, init="pca",
              random_state=0, arch="cpu")
    som = cortexsim.SOM(**kw).fit(X[:10])
    som = cortexsim.SOM(**{**kw, "n_epochs": 6, "sigma": (3.0, 0.8)}).initialize(X)
    for epoch in range(6):
        w_before = som.weights_.reshape(-1, 4)
        sg = float(som.sigma_schedule_.values(epoch, epoch + 1)[0])
        som.partial_fit(X)
        check_winners(X, w_before, som.last_winners_)
        s, want = ref_epoch(w_before, X, sg, (8, 10), False, s=som.last_winners_)
        np.testing.assert_allclose(som.weights_.reshape(-1, 4), want, atol=2e-6)
    fitted = cortexsim.SOM(**{**kw, "n_epochs": 6, "sigma": (3.0, 0.8)}).fit(X)
    np.testing.assert_array_equal(fitted.weights_, som.weights_)
    np.testing.assert_array_equal(fitted.labels_, fitted.predict(X))
