"""Missing values (NaN) in the SOM (issue 20, item 6): winners on the present components,
updates of those only, online and batch, kernels (CPU and GPU path) and estimator, each
against an independent numpy computation."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import clone

import cortexsim
from cortexsim.errors import ConfigError
from cortexsim.kernels.modes import resolve_mode
from cortexsim.kernels.som_batch import make_batch_som_kernel
from cortexsim.kernels.som_metrics import find_bmus_metric
from cortexsim.kernels.som_missing import find_bmus_missing
from cortexsim.kernels.som_variants import make_som_variant_kernel
from cortexsim.models.lattice import lattice_sq_distance


# ----------------------------------------------------------- independent references
def ref_missing_dist(metric, w, v):
    """d(v, w_j) for every unit over the present components of v (rescaled by n / p)."""
    w = np.asarray(w, np.float64)
    v = np.asarray(v, np.float64)
    p = ~np.isnan(v)
    n, k = v.size, p.sum()
    if metric == "euclidean":
        return n / k * ((w[:, p] - v[p]) ** 2).sum(-1)
    if metric == "manhattan":
        return n / k * np.abs(w[:, p] - v[p]).sum(-1)
    return 1 - (w[:, p] @ v[p]) / (np.linalg.norm(w[:, p], axis=-1) * np.linalg.norm(v[p]))


def ref_h(nb, d2, sg):
    return np.exp(-d2 / (2 * sg * sg)) if nb == "gaussian" else (np.sqrt(d2) <= sg).astype(float)


def ref_online_missing(w, X, sig, eps, D2, nb, metric, truncate=4.0):
    """Online Kohonen steps (eqs. [1], [7]) moving only the present components."""
    w = w.astype(np.float64).copy()
    reach = 1.0 if nb == "bubble" else truncate
    for v, sg, e in zip(X.astype(np.float64), sig, eps):
        s = int(np.argmin(ref_missing_dist(metric, w, v)))
        h = ref_h(nb, D2[s], sg) * (D2[s] <= (reach * sg) ** 2)
        p = ~np.isnan(v)
        w[:, p] += e * h[:, None] * (v[p] - w[:, p])
    return w


def ref_batch_missing(w, x, sg, D2, truncate=4.0):
    """One Gaussian batch epoch, per component over the samples where it is present."""
    s = np.array([np.argmin(ref_missing_dist("euclidean", w, v)) for v in x])
    H = np.exp(-D2[:, s] / (2 * sg * sg)) * (D2[:, s] <= (truncate * sg) ** 2)  # (units, samples)
    present = ~np.isnan(x)
    num = H @ np.where(present, x, 0.0)
    den = H @ present.astype(float)
    return s, np.where(den > 1e-12, num / np.where(den > 0, den, 1), w)


def holed(x, frac, rng):
    """x with a fraction of its components set to NaN, never a whole row."""
    x = x.copy()
    x[rng.random(x.shape) < frac] = np.nan
    empty = np.isnan(x).all(axis=1)
    x[empty, 0] = 0.5
    return x


# ------------------------------------------------------------------------ kernels
@pytest.mark.parametrize("metric", ["euclidean", "manhattan", "cosine"])
def test_winner_search_with_missing_values_matches_numpy(arch, metric):
    rng = np.random.default_rng(0)
    w = (rng.random((30, 4)) + 0.1).astype(np.float32)
    x = holed((rng.random((200, 4)) + 0.1).astype(np.float32), 0.3, rng)
    if metric == "cosine":  # one present component of positive data: every unit at d = 0, a tie
        x = x[(~np.isnan(x)).sum(axis=1) >= 2]
    first, second, best = find_bmus_missing(w, x, (0.0,) * 4, metric)
    d = np.stack([ref_missing_dist(metric, w, v) for v in x])
    order = np.argsort(d, axis=1, kind="stable")
    np.testing.assert_array_equal(first, order[:, 0])
    np.testing.assert_array_equal(second, order[:, 1])
    np.testing.assert_allclose(best, d[np.arange(len(x)), order[:, 0]], rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("metric", ["euclidean", "manhattan", "cosine"])
def test_winner_search_without_nan_gives_the_ordinary_answer(cpu, metric):
    rng = np.random.default_rng(1)
    w = rng.random((50, 5)).astype(np.float32)
    x = rng.random((300, 5)).astype(np.float32)
    got, want = find_bmus_missing(w, x, (0.0,) * 5, metric), find_bmus_metric(w, x, (0.0,) * 5, metric)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
    # the same terms, but the compiler may add them in another order: equal to float32 rounding
    np.testing.assert_allclose(got[2], want[2], rtol=3e-7, atol=3e-7)


@pytest.mark.parametrize("mode", ["auto", pytest.param("parallel", marks=pytest.mark.slow)])
def test_online_missing_kernel_matches_numpy(arch, mode):
    """A few online steps on a tiny hexagonal torus; "auto" is the serial mode on the CPU and the
    parallel one on a GPU (CORTEXSIM_TEST_ARCHS=vulkan); the CPU's parallel mode is slow to compile."""
    mode = resolve_mode(mode, 12)
    shape = (4, 3)
    rng = np.random.default_rng(2)
    T = 40
    X = holed(rng.random((T, 3)).astype(np.float32), 0.3, rng)
    w0 = rng.random((12, 3)).astype(np.float32)
    sig = np.geomspace(1.5, 0.7, T).astype(np.float32)
    eps = np.geomspace(0.4, 0.1, T).astype(np.float32)
    k = make_som_variant_kernel(*shape, 3, (0.0,) * 3, True, "hexagonal", "gaussian", "euclidean", mode, 4.0,
                                missing=True)
    w = w0.copy()
    win = np.zeros(T, np.int32)
    k.train(w, X, sig, eps, win, 0, T)
    n = 12
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    D2 = lattice_sq_distance(shape, "hexagonal", True, a, b)
    np.testing.assert_allclose(w, ref_online_missing(w0, X, sig, eps, D2, "gaussian", "euclidean"), atol=2e-5)


def test_online_missing_step_moves_only_present_components(cpu):
    rng = np.random.default_rng(3)
    w0 = rng.random((20, 3)).astype(np.float32)
    k = make_som_variant_kernel(4, 5, 3, (0.0,) * 3, False, "rectangular", "bubble", "manhattan", "serial", 4.0,
                                missing=True)
    w = w0.copy()
    x = np.array([[0.2, np.nan, 0.9]], np.float32)
    k.train(w, x, np.array([2.0], np.float32), np.array([0.5], np.float32), np.zeros(1, np.int32), 0, 1)
    np.testing.assert_array_equal(w[:, 1], w0[:, 1])  # the missing component: untouched, bit for bit
    moved = ~np.isclose(w[:, 0], w0[:, 0])
    assert moved.any() and not moved.all()


@pytest.mark.parametrize("mode", ["serial", pytest.param("parallel", marks=pytest.mark.slow)])
def test_online_missing_kernel_on_clean_data_is_bit_identical(cpu, mode):
    rng = np.random.default_rng(4)
    X = rng.random((300, 3)).astype(np.float32)
    w0 = rng.random((30, 3)).astype(np.float32)
    sig = np.geomspace(2.5, 0.8, 300).astype(np.float32)
    eps = np.geomspace(0.5, 0.05, 300).astype(np.float32)
    out = []
    for missing in (False, True):
        k = make_som_variant_kernel(6, 5, 3, (0.0,) * 3, True, "hexagonal", "gaussian", "euclidean", mode, 4.0,
                                    missing=missing)
        w = w0.copy()
        win = np.zeros(300, np.int32)
        k.train(w, X, sig, eps, win, 0, 300)
        out.append((w, win))
    np.testing.assert_array_equal(out[0][1], out[1][1])
    np.testing.assert_array_equal(out[0][0], out[1][0])


@pytest.mark.parametrize("torus", [pytest.param(False, marks=pytest.mark.slow), True])
def test_batch_epoch_with_missing_values_matches_numpy(arch, torus):
    import taichi as ti

    shape = (5, 6)
    rng = np.random.default_rng(5)
    x = holed(rng.random((300, 3)).astype(np.float32), 0.25, rng)
    w0 = rng.random((30, 3)).astype(np.float32)
    k = make_batch_som_kernel(*shape, 3, (0.0,) * 3, torus, "rectangular", "gaussian", "euclidean", 4.0,
                              missing=True)
    wd = ti.ndarray(ti.f32, shape=w0.shape)
    wd.from_numpy(w0)
    xd = ti.ndarray(ti.f32, shape=x.shape)
    xd.from_numpy(x)
    win = k.epoch(wd, x, xd, 1.3)
    n = 30
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    s, want = ref_batch_missing(w0, x, 1.3, lattice_sq_distance(shape, "rectangular", torus, a, b))
    np.testing.assert_array_equal(win, s)
    np.testing.assert_allclose(wd.to_numpy(), want, atol=1e-5)


def test_batch_missing_kernel_on_clean_data_is_bit_identical(cpu):
    import taichi as ti

    rng = np.random.default_rng(6)
    x = rng.random((500, 4)).astype(np.float32)
    w0 = rng.random((48, 4)).astype(np.float32)
    out = []
    for missing in (False, True):
        k = make_batch_som_kernel(6, 8, 4, (0.0,) * 4, False, "rectangular", "gaussian", "euclidean", 4.0,
                                  missing=missing)
        wd = ti.ndarray(ti.f32, shape=w0.shape)
        wd.from_numpy(w0)
        xd = ti.ndarray(ti.f32, shape=x.shape)
        xd.from_numpy(x)
        wins = [k.epoch(wd, x, xd, sg) for sg in (3.0, 2.0, 1.0)]
        out.append((wd.to_numpy(), wins))
    np.testing.assert_array_equal(out[0][0], out[1][0])
    for a, b in zip(out[0][1], out[1][1]):
        np.testing.assert_array_equal(a, b)


# -------------------------------------------------------------------- the estimator
@pytest.mark.parametrize("algorithm", ["online", "batch"])
def test_missing_ignore_on_clean_data_gives_the_same_map(cpu, algorithm):
    X = np.random.default_rng(7).random((400, 3)).astype(np.float32)
    kw = dict(shape=(6, 6), n_steps=3000, algorithm=algorithm, n_epochs=4, sigma=(2.0, 0.7), random_state=0,
              arch="cpu")
    a = cortexsim.SOM(**kw).fit(X)
    b = cortexsim.SOM(missing="ignore", **kw).fit(X)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    np.testing.assert_array_equal(a.labels_, b.labels_)


@pytest.mark.parametrize("algorithm", ["online", "batch"])
def test_estimator_trains_and_answers_queries_with_missing_values(cpu, algorithm):
    rng = np.random.default_rng(8)
    X = rng.random((600, 3)).astype(np.float32)
    Xn = holed(X, 0.2, rng)
    kw = dict(shape=(6, 6), topology="plane", n_steps=6000, algorithm=algorithm, n_epochs=8, sigma=(2.5, 0.7),
              init="pca", random_state=0, arch="cpu")
    som = cortexsim.SOM(missing="ignore", **kw).fit(Xn)
    clean = cortexsim.SOM(**kw).fit(X)
    w = som.weights_.reshape(-1, 3)
    assert np.isfinite(w).all()
    # the winners of every query, against numpy's search over the present components
    want = np.array([np.argmin(ref_missing_dist("euclidean", w, v)) for v in Xn])
    np.testing.assert_array_equal(som.predict(Xn), want)
    np.testing.assert_array_equal(som.labels_, want)
    np.testing.assert_array_equal(som.transform(Xn), np.stack(np.divmod(want, 6), axis=1))
    np.testing.assert_array_equal(som.quantization(Xn), w[want])
    np.testing.assert_array_equal(som.activation_response(Xn).ravel(), np.bincount(want, minlength=36))
    assert sum(len(v) for v in som.win_map(Xn).values()) == 600
    qe = np.mean([np.sqrt(ref_missing_dist("euclidean", w, v).min()) for v in Xn])
    assert som.quantization_error(Xn) == pytest.approx(qe, rel=1e-5)
    assert 0.0 <= som.topographic_error(Xn) < 0.2
    # the map still fits the data behind the holes about as well as one trained without them
    assert som.quantization_error(X) < 1.2 * clean.quantization_error(X)
    c = pickle.loads(pickle.dumps(som))
    np.testing.assert_array_equal(c.predict(Xn), want)
    assert clone(som).get_params()["missing"] == "ignore"


def test_partial_fit_with_missing_values_moves_only_present_components(cpu):
    rng = np.random.default_rng(9)
    w0 = rng.random((12, 2)).astype(np.float32)
    som = cortexsim.SOM(shape=(3, 4), init=w0, sigma=1.0, epsilon=0.5, arch="cpu", missing="ignore")
    som.partial_fit(np.array([[0.3, np.nan]], np.float32))
    w = som.weights_.reshape(-1, 2)
    np.testing.assert_array_equal(w[:, 1], w0[:, 1])
    s = int(np.argmin(np.abs(w0[:, 0] - 0.3)))
    assert w[s, 0] == pytest.approx(w0[s, 0] + 0.5 * (0.3 - w0[s, 0]), abs=1e-6)


def test_nan_is_refused_by_default_and_all_nan_rows_always():
    X = np.random.default_rng(10).random((50, 3)).astype(np.float32)
    X[4, 1] = np.nan
    with pytest.raises(ConfigError) as err:
        cortexsim.SOM(shape=(3, 3), n_steps=10, arch="cpu").fit(X)
    assert err.value.field == "X" and "missing='ignore'" in err.value.message
    X[7] = np.nan
    for algorithm in ("online", "batch"):
        with pytest.raises(ConfigError) as err:
            cortexsim.SOM(shape=(3, 3), n_steps=10, algorithm=algorithm, missing="ignore", arch="cpu").fit(X)
        assert err.value.field == "X" and "row 7" in err.value.message
    som = cortexsim.SOM(shape=(3, 3), n_steps=10, missing="ignore", arch="cpu").fit(np.delete(X, 7, axis=0))
    with pytest.raises(ConfigError, match="row 7"):
        som.predict(X)
    with pytest.raises(ConfigError) as err:
        cortexsim.SOM(shape=(3, 3), missing="skip").fit(X)
    assert err.value.field == "missing"
    bad = np.delete(X, 7, axis=0)
    bad[2, 0] = np.inf
    with pytest.raises(ConfigError, match="infinite"):
        cortexsim.SOM(shape=(3, 3), n_steps=10, missing="ignore", arch="cpu").fit(bad)
    col = np.delete(X, 7, axis=0)
    col[:, 2] = np.nan
    with pytest.raises(ConfigError, match="column 2"):
        cortexsim.SOM(shape=(3, 3), n_steps=10, missing="ignore", arch="cpu").fit(col)
