"""Preset validation: each kind of bad field is refused with a message naming it."""

from __future__ import annotations

from pathlib import Path

import pytest

from cortexsim.errors import ConfigError
from cortexsim.presets import load_preset, validate_preset

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@pytest.mark.parametrize("name", sorted(p.name for p in SCENES.glob("v1_*.toml")) + ["gpu_large_sheet.toml"])
def test_shipped_presets_are_valid(name):
    cfg = load_preset(SCENES / name)
    assert cfg["train"]["n_steps"] >= 1


@pytest.mark.parametrize("data,field,allowed", [
    ({"train": {"sigmaa": 2.0}}, "train.sigmaa", "allowed here"),                   # unknown key
    ({"bogus": {}}, "bogus", "allowed here"),                                        # unknown section
    ({"experiment": {"a\nb": 1}}, 'experiment."a\\nb"', "allowed here"),            # a key TOML must quote
    ({"train": {"sigma.x": 1}}, 'train."sigma.x"', "allowed here"),
    ({"train": {"sigma": -1.0}}, "train.sigma", "> 0"),                             # negative sigma
    ({"train": {"sigma": [5.0, 2.0, 1.0]}}, "train.sigma", "[initial, final]"),     # impossible schedule
    ({"train": {"sigma": [5.0, 0.0]}}, "train.sigma", "> 0"),
    ({"train": {"sigma": "wide"}}, "train.sigma", "a number or a list"),           # wrong type
    ({"train": {"epsilon": [2.0, 0.1]}}, "train.epsilon", "(0, 1]"),
    ({"train": {"n_steps": 1.5}}, "train.n_steps", "an integer"),
    ({"train": {"n_steps": 0}}, "train.n_steps", ">= 1"),
    ({"train": {"n_steps": True}}, "train.n_steps", "an integer"),
    ({"sheet": {"shape": [64]}}, "sheet.shape", "2 entries"),
    ({"sheet": {"shape": [64, 0]}}, "sheet.shape", "both >= 1"),
    ({"sheet": {"shape": [64, "a"]}}, "sheet.shape[1]", "an integer"),
    ({"sheet": {"topology": "sphere"}}, "sheet.topology", "'torus', 'plane'"),
    ({"experiment": {"arch": "tpu"}}, "experiment.arch", "'cpu'"),
    ({"experiment": {"model": "hopfield"}}, "experiment.model", "'som'"),
    ({"experiment": {"seed": -3}}, "experiment.seed", ">= 0"),
    ({"features": {"q": [3.0, 1.0]}}, "features.q", "q_min <= q_max"),
    ({"features": {"z": -1.0}}, "features.z", ">= 0"),
    ({"features": {"extent": [10.0, -1.0]}}, "features.extent", "both > 0"),
    ({"train": {"sigma": [1000.0, 1.0]}}, "train.sigma", "far larger than the sheet"),
    ({"train": {"truncate": float("nan")}}, "train.truncate", "finite"),
])
def test_bad_fields_are_refused_by_name(data, field, allowed):
    with pytest.raises(ConfigError) as err:
        validate_preset(data)
    assert err.value.field == field
    assert allowed in str(err.value), str(err.value)


def test_defaults_fill_in_and_extent_follows_sheet():
    cfg = validate_preset({"sheet": {"shape": [32, 48]}})
    assert cfg["features"]["extent"] == [48.0, 32.0]
    assert cfg["train"]["truncate"] == 4.0


def test_toml_syntax_error_names_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("[train\nsigma = 3\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_preset(p)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_preset(tmp_path / "nope.toml")
