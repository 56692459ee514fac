"""The CPU run-time estimate before a run goes on (cortexsim/run_estimate.py, runner)."""

from __future__ import annotations

import json

import numpy as np

from cortexsim.features.base import ArraySource
from cortexsim.models.som import SOM
from cortexsim import run_estimate
from cortexsim.run_estimate import estimate_message, format_duration, probe_rate
from cortexsim.runner import start_run

TINY = {
    "experiment": {"name": "tiny", "seed": 3, "arch": "cpu"},
    "sheet": {"shape": [10, 10]},
    "features": {"q": 3.0, "z": 2.0},
    "train": {"n_steps": 6_000, "sigma": [3.0, 1.0], "epsilon": [0.2, 0.05]},
    "output": {"checkpoint_every": 3_000, "snapshot_every": 3_000, "metrics_every": 3_000,
               "metrics_samples": 100},
}


def test_probe_steps_are_the_runs_own(cpu):
    x = np.random.default_rng(0).random((500, 3)).astype(np.float32)
    src = ArraySource(x)
    kw = dict(shape=(8, 8), n_steps=3000, random_state=1)
    a = SOM(**kw).initialize(src)
    probe = probe_rate(a, src, 1000, budget_s=0.05)
    assert probe["steps"] == a.t_ <= 1000 and probe["timed_steps"] == probe["steps"] - 8
    assert probe["steps_per_s"] > 0
    a.train_steps(src, 3000 - a.t_)
    b = SOM(**kw).initialize(src)
    b.train_steps(src, 3000)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    assert probe_rate(b, src, 10) is None and b.t_ == 3000


def test_run_says_how_long_before_going_on(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(run_estimate, "ANNOUNCE_MIN_S", 0.0)  # the tiny run is announced too
    run = start_run(TINY, tmp_path / "r", progress=False)
    info = json.loads((run / "run.json").read_text())
    est = info["cpu_estimate"]
    assert est["steps_per_s"] > 0 and 0 < est["remaining_steps"] < 6000
    assert info["status"] == "complete" and info["step"] == 6000
    assert "steps to go at" in capsys.readouterr().err


def test_a_short_run_is_not_announced(tmp_path, capsys):
    run = start_run(TINY, tmp_path / "r", progress=False)
    assert json.loads((run / "run.json").read_text())["cpu_estimate"]["remaining_s"] < 60
    assert "steps to go at" not in capsys.readouterr().err


def test_message_names_the_gpu_for_long_runs():
    probe = {"steps_per_s": 300.0, "timed_steps": 1000}
    long = estimate_message("gpu_large_sheet", 20_000_000, probe, "cpu")
    assert "18.5 h" in long and "needs a GPU" in long
    assert "needs a GPU" not in estimate_message("tiny", 3000, probe, "cpu")
    assert format_duration(30) == "30 s" and format_duration(600) == "10 min" and format_duration(3 * 86400) == "3.0 days"
