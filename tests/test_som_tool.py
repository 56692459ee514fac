"""The SOM as a general tool (issue 20): lattices, neighbourhoods, metrics, batch
training, initialisations and inspection, each against an independent numpy computation."""

from __future__ import annotations

import itertools
import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.metrics import adjusted_rand_score

import cortexsim
from cortexsim.errors import ConfigError
from cortexsim.kernels.som import make_som_kernel
from cortexsim.kernels.som_batch import make_batch_som_kernel
from cortexsim.kernels.som_metrics import find_bmus_metric
from cortexsim.kernels.som_variants import make_som_variant_kernel
from cortexsim.models import lattice as lat
from cortexsim.models import som_inspect

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('som_tool')


# ----------------------------------------------------------- independent references
def brute_positions(shape, hexagonal):
    """Unit centres written out loop by loop (odd rows shifted right by 1/2 on a hex lattice)."""
    h, w = shape
    pitch = np.sqrt(3) / 2 if hexagonal else 1.0
    return np.array([[c + (0.5 if hexagonal and r % 2 else 0.0), r * pitch]
                     for r in range(h) for c in range(w)])


def brute_d2(shape, hexagonal, torus):
    """(N, N) squared lattice distances: the least over the 9 periodic images of the sheet."""
    h, w = shape
    p = brute_positions(shape, hexagonal)
    pitch = np.sqrt(3) / 2 if hexagonal else 1.0
    shifts = [(a * w, b * h * pitch) for a, b in itertools.product((-1, 0, 1), repeat=2)] if torus else [(0, 0)]
    diff = p[:, None, :] - p[None, :, :]
    return np.min([((diff + np.array(s)) ** 2).sum(-1) for s in shifts], axis=0)


def ref_h(nb, d2, sg):
    d = np.sqrt(d2)
    return {"gaussian": np.exp(-d2 / (2 * sg * sg)), "bubble": (d <= sg).astype(float),
            "triangle": np.maximum(0.0, 1 - d / sg),
            "mexican_hat": (1 - d2 / sg ** 2) * np.exp(-d2 / (2 * sg * sg))}[nb]


def ref_dist(metric, w, v):
    if metric == "euclidean":
        return ((w - v) ** 2).sum(-1)
    if metric == "manhattan":
        return np.abs(w - v).sum(-1)
    return 1 - (w @ v) / (np.linalg.norm(w, axis=-1) * np.linalg.norm(v))


def ref_online(w, X, sig, eps, D2, nb, metric, truncate=4.0):
    w = w.astype(np.float64).copy()
    reach = 1.0 if nb in ("bubble", "triangle") else truncate
    for v, sg, e in zip(X.astype(np.float64), sig, eps):
        s = int(np.argmin(ref_dist(metric, w, v)))
        h = ref_h(nb, D2[s], sg) * (D2[s] <= (reach * sg) ** 2)
        w += e * h[:, None] * (v - w)
    return w


# ------------------------------------------------------------------------ lattice
@pytest.mark.parametrize("shape,hexagonal,torus", [((6, 5), True, True), ((4, 7), True, False),
                                                   ((5, 6), False, True), ((2, 3), True, True)])
def test_lattice_distances_match_brute_force_images(shape, hexagonal, torus):
    n = shape[0] * shape[1]
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    got = lat.lattice_sq_distance(shape, "hexagonal" if hexagonal else "rectangular", torus, a, b)
    np.testing.assert_allclose(got, brute_d2(shape, hexagonal, torus), atol=1e-12)


def test_hex_torus_units_have_six_neighbours_across_the_seams():
    shape = (6, 5)
    table = lat.neighbour_table(shape, "hexagonal", True)
    assert ((table >= 0).sum(axis=1) == 6).all()
    D2 = brute_d2(shape, True, True)
    for j in range(30):  # corner and edge units included: the wrap edges
        np.testing.assert_array_equal(np.sort(table[j][table[j] >= 0]), np.sort(np.flatnonzero(np.isclose(D2[j], 1.0))))
    plane = lat.neighbour_table(shape, "hexagonal", False)
    assert (plane[0] >= 0).sum() == 2 and (plane[7] >= 0).sum() == 6


def test_hex_torus_needs_even_rows():
    with pytest.raises(ConfigError) as err:
        cortexsim.SOM(shape=(5, 4), lattice="hexagonal", n_steps=10).fit(np.random.rand(20, 2))
    assert err.value.field == "lattice"
    cortexsim.SOM(shape=(5, 4), lattice="hexagonal", topology="plane", n_steps=10, arch="cpu").fit(
        np.random.rand(20, 2))


# ------------------------------------------------------------------------ kernels
CASES = [("hexagonal", True, "gaussian", "euclidean"), ("hexagonal", False, "bubble", "manhattan"),
         ("rectangular", True, "triangle", "cosine"), ("hexagonal", True, "mexican_hat", "euclidean"),
         ("rectangular", False, "gaussian", "manhattan")]


# every case in serial mode; the parallel mode (slower to compile) on a hexagonal torus and a cosine case
MODE_CASES = [("serial",) + c for c in CASES] + [("parallel",) + CASES[0], ("parallel",) + CASES[2]]


@pytest.mark.parametrize("mode,lattice,torus,nb,metric", MODE_CASES)
def test_online_variant_kernel_matches_numpy(cpu, mode, lattice, torus, nb, metric):
    shape = (6, 5)
    rng = np.random.default_rng(3)
    T = 60
    X = rng.random((T, 3)).astype(np.float32) + 0.1
    w0 = (rng.random((30, 3)) + 0.1).astype(np.float32)
    sig = np.geomspace(2.5, 0.8, T).astype(np.float32)
    eps = np.geomspace(0.3, 0.05, T).astype(np.float32)
    k = make_som_variant_kernel(*shape, 3, (0.0,) * 3, torus, lattice, nb, metric, mode, 4.0)
    w = w0.copy()
    win = np.zeros(T, np.int32)
    k.train(w, X, sig, eps, win, 0, T)
    want = ref_online(w0, X, sig, eps, brute_d2(shape, lattice == "hexagonal", torus), nb, metric)
    np.testing.assert_allclose(w, want, atol=2e-4)


def test_variant_kernel_agrees_with_the_factorised_default(cpu):
    """Rectangular + Gaussian + Euclidean through both kernels: the same rule."""
    rng = np.random.default_rng(4)
    X = rng.random((500, 2)).astype(np.float32)
    w0 = rng.random((7 * 9, 2)).astype(np.float32)
    sig = np.geomspace(3, 1, 500).astype(np.float32)
    eps = np.geomspace(0.5, 0.02, 500).astype(np.float32)
    out = []
    for k in (make_som_kernel(7, 9, 2, (0.0, 0.0), True, "serial", 4.0),
              make_som_variant_kernel(7, 9, 2, (0.0, 0.0), True, "rectangular", "gaussian", "euclidean", "serial")):
        w = w0.copy()
        k.train(w, X, sig, eps, np.zeros(500, np.int32), 0, 500)
        out.append(w)
    np.testing.assert_allclose(out[0], out[1], atol=1e-4)


@pytest.mark.parametrize("metric", ["euclidean", "manhattan", "cosine"])
def test_metric_winner_search_matches_numpy(cpu, metric):
    rng = np.random.default_rng(5)
    w = rng.random((40, 4)).astype(np.float32)
    x = rng.random((300, 4)).astype(np.float32)
    first, second, best = find_bmus_metric(w, x, (0.0,) * 4, metric)
    d = np.stack([ref_dist(metric, w.astype(np.float64), v) for v in x.astype(np.float64)])
    order = np.argsort(d, axis=1, kind="stable")
    np.testing.assert_array_equal(first, order[:, 0])
    np.testing.assert_array_equal(second, order[:, 1])
    np.testing.assert_allclose(best, d[np.arange(300), order[:, 0]], rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("lattice,torus,nb", [("hexagonal", True, "gaussian"), ("rectangular", False, "bubble"),
                                              ("hexagonal", False, "triangle")])
def test_batch_epoch_matches_kohonens_batch_rule(cpu, lattice, torus, nb):
    import taichi as ti

    shape = (6, 4)
    rng = np.random.default_rng(6)
    x = rng.random((400, 3)).astype(np.float32)
    w0 = rng.random((24, 3)).astype(np.float32)
    k = make_batch_som_kernel(*shape, 3, (0.0,) * 3, torus, lattice, nb, "euclidean", 4.0)
    wd = ti.ndarray(ti.f32, shape=w0.shape)
    wd.from_numpy(w0)
    xd = ti.ndarray(ti.f32, shape=x.shape)
    xd.from_numpy(x)
    win = k.epoch(wd, x, xd, 1.7)
    s = np.argmin(((x[:, None, :] - w0[None]) ** 2).sum(-1), axis=1)
    np.testing.assert_array_equal(win, s)
    D2 = brute_d2(shape, lattice == "hexagonal", torus)
    reach = 4.0 if nb == "gaussian" else 1.0
    H = ref_h(nb, D2[:, s], 1.7) * (D2[:, s] <= (reach * 1.7) ** 2)  # (units, samples)
    den = H.sum(1)
    want = np.where(den[:, None] > 0, H @ x / np.where(den > 0, den, 1)[:, None], w0)
    np.testing.assert_allclose(wd.to_numpy(), want, atol=1e-5)


# -------------------------------------------------------------------- the estimator
def test_batch_som_orders_a_square_and_is_deterministic(cpu):
    rng = np.random.default_rng(7)
    X = rng.random((3000, 2)).astype(np.float32)
    kw = dict(shape=(10, 10), topology="plane", lattice="hexagonal", algorithm="batch", n_epochs=15,
              sigma=(4.0, 0.8), init="pca", random_state=0, arch="cpu")
    a = cortexsim.SOM(**kw).fit(X)
    b = cortexsim.SOM(**kw).fit(X)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    assert a.t_ == 15
    assert a.topographic_error(X) < 0.05 and a.quantization_error(X) < 0.06
    c = pickle.loads(pickle.dumps(a))
    np.testing.assert_array_equal(c.predict(X[:50]), a.predict(X[:50]))
    assert clone(a).get_params() == a.get_params()


def test_pca_and_sample_initialisations(cpu):
    rng = np.random.default_rng(8)
    X = (rng.normal(size=(2000, 3)) * [3.0, 1.0, 0.1] @ np.linalg.qr(rng.normal(size=(3, 3)))[0]).astype(np.float32)
    som = cortexsim.SOM(shape=(4, 6), init="pca", random_state=0, arch="cpu").initialize(X)
    w = som.weights_.reshape(-1, 3).astype(np.float64)
    vals, vecs = np.linalg.eigh(np.cov(X, rowvar=False))
    centred = w - X.mean(0)
    assert np.abs(centred @ vecs[:, 0]).max() < 1e-3 * np.abs(centred).max()  # in the plane of PCs 1, 2
    # corners at +-2 s.d. along PC 1 (the longer side, width 6) and PC 2
    along = centred @ vecs[:, ::-1]
    np.testing.assert_allclose(np.abs(along[:, 0]).max(), 2 * np.sqrt(vals[-1]), rtol=1e-3)
    np.testing.assert_allclose(np.abs(along[:, 1]).max(), 2 * np.sqrt(vals[-2]), rtol=1e-3)
    s = cortexsim.SOM(shape=(4, 6), init="samples", random_state=0, arch="cpu").initialize(X)
    rows = s.weights_.reshape(-1, 3)
    assert all((np.abs(X - r).sum(1) == 0).any() for r in rows)


@pytest.fixture(scope="module")
def hex_som():
    from cortexsim import backend

    backend.init("cpu")
    rng = np.random.default_rng(9)
    X = rng.random((1500, 3)).astype(np.float32)
    som = cortexsim.SOM(shape=(6, 7), topology="plane", lattice="hexagonal", sigma=(2.0, 0.7),
                        n_steps=3000, random_state=1, arch="cpu").fit(X)
    return som, X


def test_distance_map_is_the_mean_neighbour_distance(hex_som):
    som, _ = hex_som
    w = som.weights_.reshape(-1, 3).astype(np.float64)
    D2 = brute_d2((6, 7), True, False)
    for scaling, f in (("mean", np.mean), ("max", np.max), ("sum", np.sum)):
        um = np.array([f(np.linalg.norm(w[np.isclose(D2[j], 1.0)] - w[j], axis=1)) for j in range(42)])
        np.testing.assert_allclose(som.distance_map(scaling).ravel(), um / um.max(), rtol=1e-5)


def test_hit_counts_win_map_labels_map_and_quantization(hex_som):
    som, X = hex_som
    idx = som.predict(X)
    hits = som.activation_response(X)
    np.testing.assert_array_equal(hits.ravel(), np.bincount(idx, minlength=42))
    wm = som.win_map(X, return_indices=True)
    assert sum(len(v) for v in wm.values()) == len(X)
    for (r, c), rows in wm.items():
        assert (idx[rows] == r * 7 + c).all()
    labels = (X[:, 0] > 0.5).astype(int)
    lm = som.labels_map(X, labels)
    for (r, c), counts in lm.items():
        assert counts[1] == int(labels[idx == r * 7 + c].sum())
    np.testing.assert_array_equal(som.quantization(X), som.weights_.reshape(-1, 3)[idx])


def test_errors_streamed_in_chunks_equal_one_pass(hex_som, monkeypatch):
    som, X = hex_som
    qe, te = som.quantization_error(X), som.topographic_error(X)
    w = som.weights_.reshape(-1, 3).astype(np.float64)
    d = ((X[:, None, :] - w[None]) ** 2).sum(-1)
    order = np.argsort(d, axis=1)
    D2 = brute_d2((6, 7), True, False)
    assert te == pytest.approx(np.mean(D2[order[:, 0], order[:, 1]] > 1 + 1e-9))
    assert qe == pytest.approx(np.sqrt(d.min(1)).mean(), rel=1e-5)
    monkeypatch.setattr(som_inspect, "QUERY_CHUNK", 100)
    monkeypatch.setattr(cortexsim.models.som, "QUERY_CHUNK", 100)
    assert som.quantization_error(X) == pytest.approx(qe, rel=1e-6)
    assert som.topographic_error(X) == te
    np.testing.assert_array_equal(som.predict(X), order[:, 0])


def test_cluster_labels_recover_separated_blobs(cpu):
    rng = np.random.default_rng(10)
    centres = np.array([[0, 0], [5, 0], [0, 5]], np.float32)
    truth = rng.integers(0, 3, 1500)
    X = centres[truth] + 0.3 * rng.normal(size=(1500, 2)).astype(np.float32)
    som = cortexsim.SOM(shape=(8, 8), topology="plane", algorithm="batch", n_epochs=10, sigma=(3.0, 1.0),
                        init="pca", random_state=0, arch="cpu").fit(X)
    assert adjusted_rand_score(truth, som.predict_clusters(X, 3)) > 0.99


@pytest.mark.parametrize("kwargs,field", [
    (dict(lattice="triangular"), "lattice"), (dict(neighborhood="cone"), "neighborhood"),
    (dict(metric="chebyshev"), "metric"), (dict(algorithm="minibatch"), "algorithm"),
    (dict(n_epochs=0), "n_epochs"), (dict(init="spiral"), "init"),
    (dict(metric="cosine", periods=(1.0, None)), "metric"),
    (dict(algorithm="batch", periods=(1.0, None)), "algorithm"),
    (dict(algorithm="batch", n_match=1), "n_match"),
])
def test_bad_tool_parameters_name_the_field(cpu, kwargs, field):
    with pytest.raises(ConfigError) as err:
        cortexsim.SOM(shape=(4, 4), n_steps=10, arch="cpu", **kwargs).fit(np.random.rand(30, 2))
    assert err.value.field == field


def test_hexagonal_online_som_follows_minisom_step_by_step(cpu):
    """The same lattice, schedule, start and stimuli as MiniSom 2.3 give the same weights
    (MiniSom's hexagonal rows run along its second index, shifted the other way: its [W-1-c, r]
    is our (r, c), a mirror image with the same lattice distances)."""
    minisom = pytest.importorskip("minisom")
    from cortexsim.features.base import ArraySource

    rng = np.random.default_rng(11)
    X = rng.random((500, 3)).astype(np.float32)
    steps, (h, w) = 300, (6, 8)
    som = cortexsim.SOM(shape=(h, w), topology="plane", lattice="hexagonal", sigma=(3.0, 1.0),
                        epsilon=(0.5, 0.05), n_steps=steps, truncate=50.0, init="pca", random_state=2, arch="cpu")
    som.initialize(X)
    w0 = som.weights_
    stimuli = som.block_stimuli(ArraySource(X), 0)[:steps]
    som.train_steps(ArraySource(X), steps)
    ms = minisom.MiniSom(w, h, 3, sigma=3.0, learning_rate=0.5, topology="hexagonal",
                         decay_function=lambda v, t, T: 0.5 * 0.1 ** (t / T))
    ms._sigma_decay_function = lambda v, t, T: 3.0 * (1 / 3.0) ** (t / T)
    ms._weights = np.ascontiguousarray(w0[:, ::-1, :].transpose(1, 0, 2), np.float64)
    ms.train(stimuli, steps)
    np.testing.assert_allclose(ms._weights.transpose(1, 0, 2)[:, ::-1, :], som.weights_, atol=1e-4)


def test_batch_partial_fit_epochs_equal_fit(cpu):
    X = np.random.default_rng(12).random((500, 2)).astype(np.float32)
    kw = dict(shape=(6, 6), algorithm="batch", n_epochs=4, sigma=(2.0, 0.5), random_state=0, arch="cpu")
    a = cortexsim.SOM(**kw).fit(X)
    b = cortexsim.SOM(**kw)
    for _ in range(4):
        b.partial_fit(X)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    assert a.t_ == b.t_ == 4


def test_plots_draw_one_cell_per_unit_on_both_lattices(hex_som):
    import matplotlib.pyplot as plt

    from cortexsim.viz.som_plots import cell_polygons, plot_component_planes, plot_hit_map, plot_u_matrix

    som, X = hex_som
    hexes = cell_polygons((6, 7), "hexagonal")
    assert hexes.shape == (42, 6, 2)
    # neighbouring hexagons share an edge: unit 0's right neighbour's leftmost corners are its rightmost
    np.testing.assert_allclose(hexes[0][:, 0].max(), hexes[1][:, 0].min(), atol=1e-12)
    assert cell_polygons((6, 7), "rectangular").shape == (42, 4, 2)
    ax = plot_u_matrix(som.distance_map(), "hexagonal", winners=som.predict(X[:50]), labels=X[:50, 0] > 0.5)
    assert len(ax.collections[0].get_paths()) == 42
    ax2 = plot_hit_map(som.activation_response(X), "rectangular")
    np.testing.assert_array_equal(ax2.collections[0].get_array(), som.activation_response(X).ravel())
    fig = plot_component_planes(som.weights_, "hexagonal")
    assert len(fig.axes) >= 3
    plt.close("all")
