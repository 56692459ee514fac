"""The models as scikit-learn estimators: parameters, fitting state, pipelines, grid
search, persistence (pickle, copy, joblib, .npz), initial weights from an array, and
the deprecated old attribute names."""

from __future__ import annotations

import copy
import pickle

import joblib
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from cortexsim.errors import ConfigError
from cortexsim.features.base import ArraySource
from cortexsim.io import load_npz
from cortexsim.models import (SOM, ElasticNet, GrowingNeuralGas, LocalLinearMap, NeuralGas,
                              TopologyRepresentingNetwork)

# arch=None: on the arch the test's fixture initialised
MAKERS = {
    "som": lambda: SOM(shape=(4, 5), sigma=(2.0, 0.5), n_steps=1500, random_state=3),
    "elastic_net": lambda: ElasticNet(shape=(4, 4), k_width=(0.5, 0.05), n_steps=1500, random_state=3),
    "neural_gas": lambda: NeuralGas(12, n_steps=1500, random_state=3),
    "trn": lambda: TopologyRepresentingNetwork(12, n_steps=1500, random_state=3),
    "gng": lambda: GrowingNeuralGas(max_units=12, insert_every=50, n_steps=1500, random_state=3),
    "llm": lambda: LocalLinearMap(8, n_steps=300, random_state=3),
}


def _data(n=600, seed=0):
    x = np.random.default_rng(seed).uniform(0, 1, (n, 3))
    return x, np.sin(3 * x[:, 0]) + x[:, 1] * x[:, 2]


def _fit(name):
    x, y = _data()
    return MAKERS[name]().fit(x, y)


def _state(m) -> dict:
    return {k: v for k, v in m.get_state().items() if isinstance(v, np.ndarray)}


def _same_state(a, b) -> None:
    sa, sb = _state(a), _state(b)
    assert sa.keys() == sb.keys()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)


# ------------------------------------------------------------ estimator basics

@pytest.mark.parametrize("name", sorted(MAKERS))
def test_init_stores_the_parameters_and_nothing_is_learned_before_fit(name):
    m = MAKERS[name]()
    assert sorted(vars(m)) == sorted(m.get_params())
    assert not [k for k in vars(m) if k.endswith("_")]
    for attr in ("t_", "seed_", "n_features_in_", "labels_"):
        assert not hasattr(m, attr), attr
    x, _ = _data(5)
    with pytest.raises(NotFittedError):
        m.predict(x)
    with pytest.raises(NotFittedError):
        m.get_state()
    with pytest.raises(NotFittedError):
        m.save("/nonexistent/never.npz")


def test_learned_attributes_say_they_are_not_fitted():
    x, _ = _data(5)
    for m, attr in ((SOM(), "weights_"), (NeuralGas(), "cluster_centers_"),
                    (TopologyRepresentingNetwork(), "edges_"), (GrowingNeuralGas(), "n_units_"),
                    (LocalLinearMap(), "centers_")):
        with pytest.raises(NotFittedError):
            getattr(m, attr)
    with pytest.raises(NotFittedError):
        SOM().transform(x)
    with pytest.raises(NotFittedError):
        NeuralGas().score(x)


def test_parameters_are_checked_when_training_starts_and_set_params_takes_effect(cpu):
    x, _ = _data()
    m = SOM(shape=(4, 5), sigma=-1.0, n_steps=500, random_state=0)  # stored as given
    assert m.sigma == -1.0
    with pytest.raises(ConfigError, match="sigma"):
        m.fit(x)
    m.set_params(sigma=(2.0, 0.5)).fit(x)
    fresh = SOM(shape=(4, 5), sigma=(2.0, 0.5), n_steps=500, random_state=0).fit(x)
    np.testing.assert_array_equal(m.weights_, fresh.weights_)
    m.set_params(sigma=1.0).fit(x)  # the next fit builds the new schedule
    assert m.sigma_schedule_(0) == 1.0
    assert not np.array_equal(m.weights_, fresh.weights_)


@pytest.mark.parametrize("name", sorted(MAKERS))
def test_clone_is_an_unfitted_copy_and_refits_identically(name, cpu):
    m = _fit(name)
    c = clone(m)
    assert c.get_params() == m.get_params() and not hasattr(c, "t_")
    x, y = _data()
    _same_state(c.fit(x, y), m)


def test_fit_returns_self_labels_and_fit_predict_transform(cpu):
    x, _ = _data()
    som = MAKERS["som"]()
    assert som.fit(x) is som
    np.testing.assert_array_equal(som.labels_, som.predict(x))
    np.testing.assert_array_equal(clone(som).fit_predict(x), som.labels_)
    np.testing.assert_array_equal(clone(som).fit_transform(x), som.transform(x))
    assert som.score(x) == pytest.approx(-som.quantization_error(x))
    ng = MAKERS["neural_gas"]().fit(x)
    assert ng.labels_.dtype == np.int64 and ng.labels_.shape == (len(x),)


def test_partial_fit_streams_and_first_call_initialises(cpu):
    x, _ = _data(900)
    a = NeuralGas(10, n_steps=900, random_state=1)
    for part in np.array_split(x, 9):
        a.partial_fit(part)
    b = NeuralGas(10, n_steps=900, random_state=1).partial_fit(x)
    assert a.t_ == b.t_ == 900
    np.testing.assert_array_equal(a.cluster_centers_, b.cluster_centers_)
    with pytest.raises(ConfigError, match="X"):
        a.partial_fit(x[:, :2])


# ------------------------------------------------------- pipelines and search

def test_pipeline_after_standard_scaler(cpu):
    x, _ = _data()
    x = x * [1.0, 100.0, 0.01] + [0.0, 50.0, -3.0]
    pipe = Pipeline([("scale", StandardScaler()), ("som", MAKERS["som"]())]).fit(x)
    z = StandardScaler().fit_transform(x)
    alone = MAKERS["som"]().fit(z)
    np.testing.assert_array_equal(pipe.predict(x), alone.predict(z))
    np.testing.assert_array_equal(pipe.transform(x), alone.transform(z))
    assert pipe.score(x) == pytest.approx(alone.score(z))
    reg = Pipeline([("scale", StandardScaler()), ("llm", MAKERS["llm"]())])
    y = np.sin(x[:, 0] * 3) + z[:, 1]
    assert reg.fit(x, y).score(x, y) > 0.8


def test_grid_search_over_n_units_by_score(cpu):
    x, _ = _data(900)
    search = GridSearchCV(NeuralGas(n_steps=1500, random_state=0), {"n_units": [2, 6, 20]}, cv=3)
    search.fit(x)
    assert search.best_params_ == {"n_units": 20}  # more units, smaller quantization error
    scores = search.cv_results_["mean_test_score"]
    assert np.all(np.diff(scores) > 0), scores
    assert search.best_estimator_.cluster_centers_.shape == (20, 3)
    x2, y2 = _data(600)
    reg = GridSearchCV(LocalLinearMap(n_steps=400, random_state=0), {"n_units": [1, 12]}, cv=3)
    assert reg.fit(x2, y2).best_params_ == {"n_units": 12}  # by R^2


# --------------------------------------------------------------- persistence

def _predictions(m):
    return m.predict(_data(50, seed=9)[0])


@pytest.mark.parametrize("name", sorted(MAKERS))
def test_pickle_deepcopy_joblib_give_identical_models(name, tmp_path, arch):
    m = _fit(name)
    before = _predictions(m)
    joblib.dump(m, tmp_path / "m.joblib")
    copies = [pickle.loads(pickle.dumps(m)), copy.deepcopy(m), joblib.load(tmp_path / "m.joblib")]
    copies.append(pickle.loads(pickle.dumps(copies[0])))  # pickled again before its first use
    for c in copies:
        np.testing.assert_array_equal(_predictions(c), before)
        _same_state(c, m)
    # and training goes on exactly as the original's would
    x, y = _data(40, seed=4)
    c = pickle.loads(pickle.dumps(m))
    _same_state(c.partial_fit(x, y), m.partial_fit(x, y))
    assert pickle.loads(pickle.dumps(MAKERS[name]())).get_params() == MAKERS[name]().get_params()


def test_unpickled_model_rebuilds_its_arrays_on_the_arch_initialised_then(arch):
    from cortexsim import backend

    backend.init("cpu")
    x, _ = _data()
    blobs, expected = [], []
    for name in ("som", "elastic_net", "trn"):
        m = _fit(name)
        blobs.append(pickle.dumps(m))
        expected.append((_predictions(m), _state(m), _state(m.partial_fit(x[:30]))))
    backend.init(arch)  # frees every Taichi array of the cpu run
    for blob, (pred, state, after) in zip(blobs, expected):
        m = pickle.loads(blob)
        np.testing.assert_array_equal(_predictions(m), pred)
        for k, v in state.items():
            np.testing.assert_array_equal(_state(m)[k], v)
        m.partial_fit(x[:30])
        for k, v in after.items():
            np.testing.assert_allclose(_state(m)[k], v, atol=1e-5)  # serial on cpu, parallel on a GPU


@pytest.mark.parametrize("name", sorted(MAKERS))
def test_save_and_load_npz_with_provenance(name, tmp_path, arch):
    m = _fit(name)
    path = m.save(tmp_path / "model.npz")
    _, meta = load_npz(path)
    assert meta["class"].endswith(type(m).__name__) and "cortexsim" in meta["versions"]
    assert meta["params"]["random_state"] == 3
    back = type(m).load(path)
    assert back.get_params() == m.get_params()
    np.testing.assert_array_equal(_predictions(back), _predictions(m))
    _same_state(back, m)
    other = NeuralGas if not isinstance(m, NeuralGas) else SOM
    with pytest.raises(ConfigError, match="holds a"):
        other.load(path)


def test_save_keeps_an_init_array(tmp_path, cpu):
    w = np.random.default_rng(0).uniform(0, 1, (6, 2)).astype(np.float32)
    m = NeuralGas(6, init=w, n_steps=10, random_state=0).initialize()
    back = NeuralGas.load(m.save(tmp_path / "ng.npz"))
    np.testing.assert_array_equal(back.init, w)
    np.testing.assert_array_equal(back.cluster_centers_, w)


# ------------------------------------------------------- initial weights (init=array)

def test_init_array_seeds_the_map_as_set_state_did(cpu):
    rng = np.random.default_rng(4)
    w = rng.uniform(0, 1, (12, 5))
    x = rng.uniform(0, 1, (200, 5))
    kw = dict(shape=(3, 4), topology="plane", sigma=(2.0, 0.5), n_steps=200, random_state=2, n_match=3)
    new = SOM(init=w, **kw).initialize()
    np.testing.assert_array_equal(new.weights_.reshape(12, 5), w.astype(np.float32))
    old = SOM(**kw)
    old.set_state({"weights": w, "t": 0, "seed": 2, "periods": np.zeros(5)})
    _same_state(new.partial_fit(x), old.partial_fit(x))
    as_sheet = SOM(init=w.reshape(3, 4, 5), **kw).initialize()  # (H, W, D) works too
    np.testing.assert_array_equal(as_sheet.weights_, SOM(init=w, **kw).initialize().weights_)
    fitted = SOM(init=w, **kw).fit(x)  # fit starts from the array too
    stepped = SOM(init=w, **kw).initialize()
    stepped.train_steps(ArraySource(x), 200)
    _same_state(fitted, stepped)


def test_init_array_is_checked():
    x, _ = _data(20)
    for m in (SOM(shape=(2, 2), init=np.zeros((3, 3))), NeuralGas(4, init=np.zeros((4, 2))),
              NeuralGas(4, init=np.full((4, 3), np.nan)), SOM(init="spiral")):
        with pytest.raises(ConfigError) as err:
            m.fit(x)
        assert err.value.field == "init", str(err.value)
    with pytest.raises(ConfigError, match="X: is needed"):
        NeuralGas(4).initialize()


def test_local_linear_map_initialize_uses_an_init_array(cpu):
    rng = np.random.default_rng(0)
    c = rng.uniform(-1, 1, (6, 3))
    m = LocalLinearMap(6, 3, 2, cooperation="graph", n_steps=50, random_state=None).initialize(
        c, np.zeros(2), np.zeros((2, 3)))
    np.testing.assert_array_equal(m.gas_.init, c)
    np.testing.assert_array_equal(m.centers_, c.astype(np.float32).astype(np.float64))
    assert isinstance(m.gas_, TopologyRepresentingNetwork) and m.gas_.seed_ == 0 and m.t_ == 0


def test_local_linear_map_regression(cpu):
    x, y = _data(800)
    m = LocalLinearMap(16, n_steps=1500, random_state=0).fit(x, y)
    assert m.predict(x).shape == (800,) and m.score(x, y) > 0.95
    y2 = np.stack([y, -2 * y], axis=1)
    m2 = LocalLinearMap(16, n_steps=1500, random_state=0).fit(x, y2)
    assert m2.predict(x).shape == (800, 2)
    np.testing.assert_allclose(m2.predict(x)[:, 0], m.predict(x), atol=1e-9)
    with pytest.warns(DeprecationWarning, match="1-D sample"):
        one = m2.predict(x[0])
    np.testing.assert_array_equal(one, m2.predict(x[:1])[0])


# ------------------------------------------------------------ deprecated names

def test_old_attribute_names_warn_and_still_work(cpu):
    x, y = _data()
    som = MAKERS["som"]().fit(x)
    with pytest.warns(DeprecationWarning, match="weights_"):
        np.testing.assert_array_equal(som.weights, som.weights_)
    w = som.weights_ * 0.5
    with pytest.warns(DeprecationWarning):
        som.weights = w
    np.testing.assert_array_equal(som.weights_, w)
    with pytest.warns(DeprecationWarning):
        assert som.sigma_schedule is som.sigma_schedule_ and som.epsilon_schedule is som.epsilon_schedule_
    with pytest.warns(DeprecationWarning, match="n_match"):
        assert som.n_match_ == 3
    en = MAKERS["elastic_net"]().fit(x)
    with pytest.warns(DeprecationWarning):
        assert en.k_schedule is en.k_schedule_ and en.alpha_schedule is en.alpha_schedule_
    trn = MAKERS["trn"]().fit(x)
    with pytest.warns(DeprecationWarning):
        assert trn.lam_schedule is trn.lam_schedule_ and trn.lifetime_schedule is trn.lifetime_schedule_
    with pytest.warns(DeprecationWarning):
        trn2 = TopologyRepresentingNetwork(12, n_steps=10)._start(x)
    assert trn2.t_ == 0
    llm = MAKERS["llm"]().fit(x, y)
    for old in ("theta", "jacobian", "centers", "gas", "coop_schedule", "theta_schedule",
                "jacobian_schedule", "aux_schedule"):
        with pytest.warns(DeprecationWarning, match=old):
            value = getattr(llm, old)
        assert value is getattr(llm, old + "_") or np.array_equal(value, getattr(llm, old + "_"))
    with pytest.warns(DeprecationWarning):
        llm.jacobian[:] = 0.0  # in place, as the robot tests do
    assert not llm.jacobian_.any()
    with pytest.warns(DeprecationWarning):
        assert llm.params["lam"] == llm.lam
