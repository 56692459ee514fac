"""The estimators' checks (cortexsim.validation) and the memory estimate (cortexsim.memory).

Every model refuses bad parameters, and data with NaN/inf, of the wrong width
after the first fit, not 2-D, or empty, with a ConfigError naming it; a map
too large for this machine is refused by the same estimate in the presets
and in the models, before anything is allocated.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cortexsim import memory
from cortexsim.errors import ConfigError
from cortexsim.models import SOM, ElasticNet, GrowingNeuralGas, NeuralGas, TopologyRepresentingNetwork
from cortexsim.models.local_linear import LocalLinearMap
from cortexsim.validation import check_array, check_int, check_number, check_schedule

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('validation')

def _maker(cls, **base):
    return lambda **kw: cls(**{**base, **kw})


MODELS = {"som": _maker(SOM, shape=(3, 3), n_steps=20, arch="cpu", random_state=0),
          "elastic_net": _maker(ElasticNet, shape=(3, 3), n_steps=20, arch="cpu", random_state=0),
          "neural_gas": _maker(NeuralGas, n_units=6, n_steps=20, arch="cpu", random_state=0),
          "trn": _maker(TopologyRepresentingNetwork, n_units=6, n_steps=20, arch="cpu", random_state=0),
          "gng": _maker(GrowingNeuralGas, max_units=6, insert_every=5, n_steps=20, random_state=0)}

BAD_PARAMS = [  # (model, keyword, value)
    ("som", "sigma", math.nan), ("som", "sigma", "12"), ("som", "sigma", True), ("som", "epsilon", math.inf),
    ("som", "truncate", math.nan), ("som", "n_match", 0), ("som", "periods", 5), ("som", "periods", [math.nan]),
    ("som", "random_state", -1), ("som", "random_state", 1.5), ("som", "arch", "tpu"), ("som", "kernel_mode", 3),
    ("som", "chunk_size", True), ("som", "dim", 0),
    ("elastic_net", "beta", math.nan), ("elastic_net", "beta", -1.0), ("elastic_net", "alpha", 2.0),
    ("elastic_net", "k_width", (1.0, math.inf)), ("elastic_net", "topology", "sphere"),
    ("neural_gas", "tol", math.nan), ("neural_gas", "lam", (1.0, -1.0)), ("neural_gas", "epsilon", 1.5),
    ("neural_gas", "n_epochs", 0), ("neural_gas", "init", None), ("neural_gas", "periods", "ab"),
    ("trn", "lifetime", math.nan), ("trn", "random_state", "seed"),
    ("gng", "eps_b", math.nan), ("gng", "decay", math.inf), ("gng", "alpha", 0.0), ("gng", "max_age", 2.5),
    ("gng", "dim", -2), ("gng", "random_state", -5),
]


@pytest.mark.parametrize("model,key,value", BAD_PARAMS)
def test_bad_parameters_name_the_parameter(model, key, value):
    m = MODELS[model](**{key: value})  # stored as given: checked when training starts
    with pytest.raises(ConfigError) as err:
        m.fit(np.random.default_rng(0).uniform(0, 1, (20, 2)))
    assert err.value.field.split("[")[0] == key, str(err.value)


BAD_X = {"nan": [[0.0, math.nan]] * 4, "inf": [[0.0, math.inf]] * 4, "beyond float32": [[0.0, 1e300]] * 4,
         "1-D": [0.1, 0.2, 0.3], "3-D": np.zeros((2, 2, 2)), "no rows": np.zeros((0, 2)),
         "no columns": np.zeros((4, 0)), "strings": [["a", "b"]], "ragged": [[1.0], [1.0, 2.0]],
         "complex": np.ones((3, 2), complex), "object": np.array([[None, 1.0]], dtype=object)}


@pytest.mark.parametrize("bad", sorted(BAD_X))
@pytest.mark.parametrize("model", sorted(MODELS))
def test_bad_training_data_is_refused_before_any_work(model, bad):
    for fit in ("fit", "partial_fit"):
        with pytest.raises(ConfigError) as err:
            getattr(MODELS[model](), fit)(BAD_X[bad])
        assert err.value.field == "X", str(err.value)


@pytest.fixture(scope="module")
def fitted():
    from cortexsim import backend

    backend.init("cpu")
    x = np.random.default_rng(0).uniform(0, 1, (200, 2))
    return {name: make().fit(x) for name, make in MODELS.items()}


QUERIES = {"som": ("predict", "transform", "quantization_error", "topographic_error", "partial_fit"),
           "elastic_net": ("predict", "quantization_error", "partial_fit"),
           "neural_gas": ("predict", "quantization_error", "distortion", "partial_fit"),
           "trn": ("predict", "topographic_error", "partial_fit"),
           "gng": ("predict", "quantization_error", "partial_fit")}


@pytest.mark.parametrize("model", sorted(MODELS))
def test_bad_data_after_fit(fitted, model):
    m = fitted[model]
    bad = dict(BAD_X, **{"3 columns": np.zeros((4, 3)), "1 column": np.zeros((4, 1))})
    for query in QUERIES[model]:
        for name, x in bad.items():
            with pytest.raises(ConfigError) as err:
                getattr(m, query)(x)
            assert err.value.field == "X", f"{query}({name}): {err.value}"
        getattr(m, query)(np.full((3, 2), 0.5))  # and good data still works


def test_bad_weights_are_refused(fitted):
    with pytest.raises(ConfigError, match="weights"):
        fitted["som"].weights_ = np.zeros((2, 2))
    with pytest.raises(ConfigError, match="weights"):
        fitted["som"].weights_ = np.full((3, 3, 2), np.nan)
    with pytest.raises(ConfigError, match="cluster_centers_"):
        fitted["neural_gas"].cluster_centers_ = np.zeros((6, 3))


def test_local_linear_map_parameters(cpu):
    x, y = np.zeros((10, 2)), np.zeros(10)
    with pytest.raises(ConfigError, match="aux_offset_scale"):
        LocalLinearMap(aux_offset_scale=math.nan).fit(x, y)
    with pytest.raises(ConfigError, match="theta_epsilon"):
        LocalLinearMap(theta_epsilon=(1.5, 0.1)).fit(x, y)
    with pytest.raises(ConfigError, match="in_dim"):
        LocalLinearMap(in_dim=True).fit(x, y)


# ------------------------------------------------------------------ memory

@pytest.mark.parametrize("make,field", [
    (lambda: SOM(shape=(200_000, 200_000), arch="cpu"), "shape"),
    (lambda: ElasticNet(shape=(100_000, 100_000), arch="cpu"), "shape"),
    (lambda: NeuralGas(10 ** 11, arch="cpu"), "n_units"),
    (lambda: GrowingNeuralGas(max_units=10 ** 6), "max_units"),
])
def test_a_map_larger_than_the_machine_is_refused(make, field, cpu):
    with pytest.raises(ConfigError) as err:
        make().fit(np.random.default_rng(0).uniform(0, 1, (50, 2)))
    assert err.value.field == field
    assert "needs" in str(err.value) and "this machine has" in str(err.value)


def test_the_preset_and_the_model_share_the_estimate():
    from cortexsim.presets import validate_preset

    with pytest.raises(ConfigError) as err:
        validate_preset({"sheet": {"shape": [200_000, 200_000]}})
    host, _ = memory.map_bytes(200_000 * 200_000, 5)
    assert str(err.value) == (f"sheet.shape: 200000 x 200000 units x 5 dims needs {memory.format_bytes(host)} "
                              f"of memory; this machine has {memory.format_bytes(memory.host_memory_bytes())}")
    validate_preset({"sheet": {"shape": [512, 512]}})


def test_gpu_memory_is_checked_where_known(monkeypatch):
    monkeypatch.setattr(memory, "gpu_memory_bytes", lambda: 10 ** 9)
    monkeypatch.setattr(memory, "host_memory_bytes", lambda: 10 ** 12)
    n = 10 ** 8  # 2 GB of float32 weights on the device, 8 GB on the host at initialisation
    memory.check_map_memory("sheet.shape", "10000 x 10000 units", n, 5, "cpu")
    with pytest.raises(ConfigError, match="needs 2 GB of GPU memory; this GPU has 1 GB"):
        memory.check_map_memory("sheet.shape", "10000 x 10000 units", n, 5, "cuda")
    monkeypatch.setattr(memory, "gpu_memory_bytes", lambda: None)  # Vulkan, Metal: unknown
    memory.check_map_memory("sheet.shape", "10000 x 10000 units", n, 5, "cuda")


def test_kohonen_controller_shape_is_checked():
    from cortexsim.robot.controllers.settings import load_settings, preset_path
    from cortexsim.config import load_toml

    raw = load_toml(preset_path("kohonen"))
    raw["controller"]["shape"] = [100_000, 100_000]
    with pytest.raises(ConfigError, match="controller.shape: 100000 x 100000 units"):
        load_settings(raw)


def test_format_bytes():
    assert [memory.format_bytes(n) for n in (512, 2.5e9, 8e11, 3.2e12)] == ["512 B", "2.5 GB", "800 GB", "3.2 TB"]


# ------------------------------------------------------------------ helpers

def test_nan_fails_every_range():
    for kw in ({}, {"low": 0.0}, {"high": 1.0}, {"low": 0.0, "high": 1.0, "low_open": True}):
        with pytest.raises(ConfigError, match="finite"):
            check_number(math.nan, "x", **kw)
    with pytest.raises(ConfigError, match="finite"):
        check_number(10 ** 400, "x")
    with pytest.raises(ConfigError):
        check_int(True, "n")
    with pytest.raises(ConfigError, match="got 3.0"):
        check_int(3.0, "n")
    assert check_int(np.int64(3), "n", 1) == 3
    with pytest.raises(ConfigError, match="sigma"):
        check_schedule("12", "sigma", 10)
    assert check_array([[1, 2]], n_features=(1, 2)).dtype == np.float32


def test_copied_presets_find_the_shipped_scene_and_arm(tmp_path):
    """A shipped preset copied elsewhere still finds softarm.xml / softarm_3dof.toml."""
    from cortexsim.catalog import SCENES_DIR
    from cortexsim.robot.controllers.settings import load_settings
    from cortexsim.robot.scene import load_preset

    for name in ("softarm.toml", "robot_trn.toml"):
        (tmp_path / name).write_bytes((SCENES_DIR / name).read_bytes())
    assert load_preset(tmp_path / "softarm.toml")["scene"]["mjcf"] == str((SCENES_DIR / "softarm.xml").resolve())
    assert load_settings(tmp_path / "robot_trn.toml")["arm_preset"]["preset_path"].startswith(str(SCENES_DIR))
    text = (SCENES_DIR / "robot_dls.toml").read_text().replace('"softarm_3dof.toml"', '"nope.toml"')
    (tmp_path / "bad.toml").write_text(text)
    with pytest.raises(ConfigError, match="^arm.preset: 'nope.toml'"):
        load_settings(tmp_path / "bad.toml")
