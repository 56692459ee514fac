"""Run folders: outputs, provenance, interruption and resume, CLI errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from pictures import assert_is_picture
from cortexsim.io import load_npz
from cortexsim.presets import validate_preset
from cortexsim.runner import RunInterrupted, resume_run, start_run

SMALL = {
    "experiment": {"name": "tiny", "seed": 3, "arch": "cpu"},
    "sheet": {"shape": [12, 12]},
    "features": {"q": 3.0, "z": 2.0},
    "train": {"n_steps": 12_000, "sigma": [4.0, 1.0], "epsilon": [0.2, 0.05]},
    "output": {"checkpoint_every": 4_000, "snapshot_every": 6_000, "metrics_every": 3_000,
               "metrics_samples": 200},
}


def test_run_folder_has_outputs_and_provenance(tmp_path):
    run = start_run(SMALL, tmp_path / "r", progress=False)
    for name in ("config.toml", "run.json", "metrics.csv", "checkpoint.npz", "weights.npz", "map.png"):
        assert (run / name).is_file(), name
    assert sorted(p.name for p in (run / "snapshots").iterdir()) == ["weights_000006000.npz"]
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "complete" and info["step"] == 12_000 and info["arch"] == "cpu"
    assert info["versions"]["taichi"]
    arrays, meta = load_npz(run / "weights.npz")
    assert arrays["weights"].shape == (12, 12, 5)
    assert meta["seed"] == 3 and meta["arch"] == "cpu" and meta["config"]["sheet"]["shape"] == [12, 12]
    lines = (run / "metrics.csv").read_text().strip().splitlines()
    assert lines[0].startswith("step,sigma,epsilon,quantization_error,topographic_error")
    assert [int(l.split(",")[0]) for l in lines[1:]] == [0, 3000, 6000, 9000, 12000]
    # no temporary files left behind by the atomic writes
    assert not list(run.rglob("*.tmp"))


def test_interrupted_and_resumed_equals_uninterrupted(tmp_path):
    full = start_run(SMALL, tmp_path / "full", progress=False)
    with pytest.raises(RunInterrupted) as err:
        start_run(SMALL, tmp_path / "cut", progress=False, stop_after=5_000)
    assert err.value.step == 5_000
    info = json.loads((tmp_path / "cut" / "run.json").read_text())
    assert info["status"] == "interrupted"
    resumed = resume_run(tmp_path / "cut", progress=False)
    a, _ = load_npz(full / "weights.npz")
    b, _ = load_npz(resumed / "weights.npz")
    np.testing.assert_array_equal(a["weights"], b["weights"])
    # the metrics history is continuous, without duplicated rows
    steps = [int(l.split(",")[0]) for l in (resumed / "metrics.csv").read_text().splitlines()[1:]]
    assert steps == [0, 3000, 6000, 9000, 12000]


def test_refuses_to_overwrite_and_to_resume_complete(tmp_path):
    run = start_run(SMALL, tmp_path / "r", progress=False)
    with pytest.raises(ConfigError, match="not empty"):
        start_run(SMALL, run, progress=False)
    with pytest.raises(ConfigError, match="already complete"):
        resume_run(run, progress=False)
    with pytest.raises(ConfigError, match="not a run folder"):
        resume_run(tmp_path, progress=False)


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "cortexsim.cli", *args], capture_output=True, text=True,
                          timeout=300, **kw)


def test_cli_bad_preset_gives_one_clear_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[train]\nsigma = -2.0\n")
    r = _cli("run", str(p), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "error: train.sigma: must be a number > 0" in r.stderr
    assert "Traceback" not in r.stderr


def test_cli_unknown_arch_is_refused(tmp_path):
    r = _cli("run", "scenes/v1_orientation_ocularity.toml", "--arch", "tpu", cwd=Path(__file__).parents[1])
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_cli_ctrl_c_writes_checkpoint_and_exits_130(tmp_path):
    preset = tmp_path / "p.toml"
    import tomli_w

    # far more steps than can run before the signal, however fast the kernel (12 x 12 units
    # run ~10^6 steps a second)
    n_steps = 300_000_000
    cfg = validate_preset({**SMALL, "train": {**SMALL["train"], "n_steps": n_steps},
                           "output": {**SMALL["output"], "checkpoint_every": 1_000_000}})
    preset.write_text(tomli_w.dumps(cfg))
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cortexsim.cli", "run", str(preset), "--out", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for _ in range(600):  # wait (up to ~2 min) until training has started
        if (out / "metrics.csv").is_file():
            break
        time.sleep(0.2)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "cortexsim resume" in err
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "interrupted" and 0 < info["step"] < n_steps
    _, meta = load_npz(out / "checkpoint.npz")
    assert meta["step"] == info["step"]


def test_structureless_map_still_completes_with_a_figure(tmp_path):
    """q = 0 and z = 0: nothing to find in the map, yet the run completes and draws it."""
    cfg = {**SMALL, "features": {"q": 0.0, "z": 0.0}, "train": {**SMALL["train"], "n_steps": 2_000}}
    run = start_run(cfg, tmp_path / "flat", progress=False)
    assert json.loads((run / "run.json").read_text())["status"] == "complete"
    assert_is_picture(run / "map.png")


def test_image_features_preset_builds_an_image_source():
    from cortexsim.runner import build_source

    cfg = validate_preset({"sheet": {"shape": [16, 16]}, "features": {"kind": "images", "images": ["camera"],
                                                                      "gain": 4.0, "stride": 8}})
    src = build_source(cfg)
    x = src.sample(100, np.random.default_rng(0))
    assert x.shape == (100, 5) and np.isfinite(x).all()
    assert (x[:, :2] >= 0).all() and (x[:, 0] <= 16).all()
    with pytest.raises(ConfigError, match="features.images"):
        validate_preset({"features": {"kind": "images", "images": []}})
