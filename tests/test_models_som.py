"""SOM and elastic-net models: self-organisation, reproducibility, the sklearn-like face."""

from __future__ import annotations

import numpy as np
import pytest

import cortexsim
from cortexsim.errors import ConfigError
from cortexsim.features import CorticalFeatures


def test_chain_unfolds_into_ordered_map(arch):
    """A 1-D chain on uniform [0, 1] data ends monotonic (Kohonen 1982's ordering)."""
    rng = np.random.default_rng(0)
    X = rng.random((20_000, 1)).astype(np.float32)
    som = cortexsim.SOM(shape=(1, 30), topology="plane", sigma=(8.0, 0.7), epsilon=(0.5, 0.02),
                        n_steps=20_000, random_state=3, arch=arch)
    som.fit(X)
    w = som.weights_[0, :, 0]
    d = np.diff(w)
    assert (d > 0).all() or (d < 0).all(), w
    assert som.topographic_error(X[:5000]) < 0.02
    # the ordered chain covers the interval nearly evenly
    assert abs(w.min() - 0.0) < 0.05 and abs(w.max() - 1.0) < 0.05


def test_sheet_unfolds_on_square(arch):
    rng = np.random.default_rng(1)
    X = rng.random((30_000, 2)).astype(np.float32)
    som = cortexsim.SOM(shape=(12, 12), topology="plane", sigma=(6.0, 0.8), epsilon=(0.5, 0.02),
                        n_steps=30_000, random_state=4, arch=arch)
    som.fit(X)
    # ordered: topographic error small, and the weights' rows/columns are monotone in one
    # coordinate each (up to the map's orientation)
    assert som.topographic_error(X[:5000]) < 0.05
    w = som.weights_
    assert som.quantization_error(X[:5000]) < 0.06
    gx = np.sign(np.diff(w[..., 0], axis=1)).mean()
    gy = np.sign(np.diff(w[..., 1], axis=0)).mean()
    gx2 = np.sign(np.diff(w[..., 0], axis=0)).mean()
    gy2 = np.sign(np.diff(w[..., 1], axis=1)).mean()
    assert max(min(abs(gx), abs(gy)), min(abs(gx2), abs(gy2))) > 0.95


def test_same_seed_same_weights_different_seed_differs(cpu):
    src = CorticalFeatures(extent=(16, 16), q=3.0, z=2.0)
    kw = dict(shape=(16, 16), sigma=(4.0, 1.0), epsilon=(0.2, 0.05), n_steps=6000, arch="cpu")
    a = cortexsim.SOM(random_state=7, **kw).fit(src).weights_
    b = cortexsim.SOM(random_state=7, **kw).fit(src).weights_
    c = cortexsim.SOM(random_state=8, **kw).fit(src).weights_
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.1


def test_chunking_does_not_change_the_result(cpu):
    """Online semantics are exact: chunk boundaries (kernel launches) change nothing."""
    src = CorticalFeatures(extent=(12, 12), q=3.0, z=2.0)
    kw = dict(shape=(12, 12), sigma=(4.0, 1.0), n_steps=9000, random_state=1, arch="cpu")
    a = cortexsim.SOM(chunk_size=65_536, **kw).fit(src).weights_
    b = cortexsim.SOM(chunk_size=1_000, **kw).fit(src).weights_
    np.testing.assert_array_equal(a, b)


def test_serial_and_parallel_modes_agree(cpu):
    src = CorticalFeatures(extent=(10, 10), q=2.0, z=1.0)
    kw = dict(shape=(10, 10), sigma=(3.0, 1.0), n_steps=3000, random_state=2, arch="cpu")
    a = cortexsim.SOM(kernel_mode="serial", **kw).fit(src).weights_
    b = cortexsim.SOM(kernel_mode="parallel", **kw).fit(src).weights_
    np.testing.assert_allclose(a, b, atol=1e-4)


def test_partial_fit_presents_rows_in_order(cpu):
    """partial_fit(X) then partial_fit(Y) equals partial_fit(concat(X, Y))."""
    rng = np.random.default_rng(5)
    X = rng.random((2000, 3)).astype(np.float32)
    kw = dict(shape=(6, 6), sigma=(2.0, 0.5), n_steps=2000, random_state=0, arch="cpu")
    a = cortexsim.SOM(**kw).partial_fit(X[:700]).partial_fit(X[700:])
    b = cortexsim.SOM(**kw).partial_fit(X)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    assert a.t_ == 2000


def test_transform_predict_shapes_and_consistency(cpu):
    rng = np.random.default_rng(6)
    X = rng.random((500, 2)).astype(np.float32)
    som = cortexsim.SOM(shape=(5, 7), topology="plane", sigma=(2.0, 0.5), n_steps=2000,
                        random_state=0, arch="cpu").fit(X)
    idx = som.predict(X)
    rc = som.transform(X)
    assert rc.shape == (500, 2)
    np.testing.assert_array_equal(rc[:, 0] * 7 + rc[:, 1], idx)
    w = som.weights_.reshape(-1, 2)
    brute = np.argmin(((X[:, None] - w[None]) ** 2).sum(-1), axis=1)
    np.testing.assert_array_equal(idx, brute)


def test_periodic_inputs_wrap(cpu):
    """On periodic x, weights stay in [0, period) and the map is continuous across the seam."""
    src = CorticalFeatures(extent=(16, 16), periodic=True, q=0.0, z=0.0)
    som = cortexsim.SOM(shape=(16, 16), sigma=(5.0, 1.0), n_steps=20_000, random_state=1,
                        init="retinotopic", arch="cpu").fit(src)
    w = som.weights_
    assert (w[..., :2] >= 0).all() and (w[..., :2] < 16).all()
    # neighbouring units are close the short way round: retinotopy is smooth on the torus
    dx = np.diff(np.concatenate([w[..., 0], w[:, :1, 0]], axis=1), axis=1)
    dx = dx - 16 * np.round(dx / 16)
    assert np.abs(dx).max() < 3.0


def test_elastic_net_forms_smooth_retinotopy(arch):
    rng = np.random.default_rng(2)
    X = rng.random((20_000, 2)).astype(np.float32)
    en = cortexsim.ElasticNet(shape=(10, 10), topology="plane", k_width=(0.2, 0.02),
                              alpha=(0.5, 0.05), beta=0.2, n_steps=20_000, random_state=1, arch=arch)
    en.fit(X)
    # a 10x10 net evenly spread over the unit square has a mean error ~0.038
    assert en.quantization_error(X[:3000]) < 0.06
    assert en.topographic_error(X[:3000]) < 0.02
    w = en.weights_
    assert w[..., 0].max() - w[..., 0].min() > 0.7  # spread out, not collapsed by the tension


@pytest.mark.parametrize("kwargs,field", [
    (dict(shape=(0, 4)), "shape"),
    (dict(shape=(3,)), "shape"),
    (dict(topology="sphere"), "topology"),
    (dict(sigma=-1.0), "sigma"),
    (dict(sigma=(1.0, 2.0, 3.0)), "sigma"),
    (dict(epsilon=(1.5, 0.1)), "epsilon"),
    (dict(n_steps=0), "n_steps"),
    (dict(truncate=0.0), "truncate"),
    (dict(init="spiral"), "init"),
    (dict(kernel_mode="fast"), "kernel_mode"),
])
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(ConfigError) as err:
        som = cortexsim.SOM(**kwargs)
        som.fit(np.random.rand(10, 2))
    assert err.value.field == field


def test_nan_input_is_refused(cpu):
    X = np.random.rand(100, 2)
    X[17, 1] = np.nan
    with pytest.raises(ConfigError, match="row 17"):
        cortexsim.SOM(shape=(3, 3), n_steps=10, arch="cpu").fit(X)


def test_unstable_elastic_net_is_refused():
    with pytest.raises(ConfigError) as err:
        cortexsim.ElasticNet(k_width=5.0, alpha=0.5, beta=1.0).fit(np.random.rand(10, 2))
    assert err.value.field == "beta"
