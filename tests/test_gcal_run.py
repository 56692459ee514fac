"""GCAL through the presets and the runner: the same run folder, checkpoints and resume as the SOM."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.io import load_npz
from cortexsim.presets import load_preset, validate_preset
from cortexsim.runner import RunInterrupted, resume_run, start_run

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def _tiny() -> dict:
    cfg = load_preset(SCENES / "gcal.toml")
    # 4 grating phases (the presets' 16 cost 4x the measurement; the protocol does not matter here)
    cfg["gcal"].update(area=1.0, v1_density=10.0, lgn_density=12.0, retina_density=12.0, n_phases=4)
    cfg["train"]["n_steps"] = 16
    cfg["output"].update(checkpoint_every=8, snapshot_every=8, metrics_every=16)
    return validate_preset(cfg)


@pytest.mark.parametrize("name", ["gcal.toml", "gcal_paper.toml"])
def test_gcal_presets_are_valid(name):
    cfg = load_preset(SCENES / name)
    assert cfg["experiment"]["model"] == "gcal" and cfg["train"]["n_steps"] == 20_000
    assert cfg["gcal"]["lgn_strength"] == 14.0 and cfg["gcal"]["aff_strength"] == 1.5


def test_paper_preset_is_the_papers_density():
    g = load_preset(SCENES / "gcal_paper.toml")["gcal"]
    assert (g["area"], g["v1_density"], g["analysis_area"]) == (1.5, 98.0, 1.0)


@pytest.mark.parametrize("change,field", [
    ({"gcal": {"v1_density": -2.0}}, "gcal.v1_density"),
    ({"gcal": {"v1_density": 1.0}}, "gcal.v1_density"),          # one unit per side: no map
    ({"gcal": {"analysis_area": 2.0}}, "gcal.analysis_area"),     # larger than V1
    ({"gcal": {"gain_control": 1}}, "gcal.gain_control"),
    ({"gcal": {"smoothing": 1.0}}, "gcal.smoothing"),
    ({"gcal": {"n_orientations": 4}}, "gcal.n_orientations"),
    ({"gcal": {"densty": 3.0}}, "gcal.densty"),
])
def test_bad_gcal_fields_are_refused_by_name(change, field):
    data = {"experiment": {"model": "gcal"}}
    for k, v in change.items():
        data.setdefault(k, {}).update(v)
    with pytest.raises(ConfigError) as exc:
        validate_preset(data)
    assert exc.value.field == field


def test_run_folder_checkpoint_and_resume_match_an_uninterrupted_run(cpu, tmp_path):
    cfg = _tiny()
    whole = start_run(copy.deepcopy(cfg), tmp_path / "whole", progress=False)
    for f in ("config.toml", "run.json", "metrics.csv", "checkpoint.npz", "weights.npz", "map.png",
              "orientation_map.npz", "snapshots/weights_000000008.npz"):
        assert (whole / f).is_file(), f
    info = json.loads((whole / "run.json").read_text())
    assert info["status"] == "complete" and info["step"] == 16
    header = (whole / "metrics.csv").read_text().splitlines()[0]
    assert header == "step,mean_activity,mean_threshold,selectivity,rho,elapsed_s"
    snap, _ = load_npz(whole / "snapshots/weights_000000008.npz")
    assert snap["preference"].shape == snap["selectivity"].shape == (10, 10)
    from cortexsim.gcal_run import stability_indices

    si = stability_indices(whole)
    assert [step for step, _ in si] == [8] and -1 <= si[0][1] <= 1

    with pytest.raises(RunInterrupted):
        start_run(copy.deepcopy(cfg), tmp_path / "cut", progress=False, stop_after=8)
    resume_run(tmp_path / "cut", progress=False)
    a, _ = load_npz(whole / "checkpoint.npz")
    b, _ = load_npz(tmp_path / "cut" / "checkpoint.npz")
    for name in ("w_aff", "w_inh", "theta", "avg"):
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
