"""``cortexsim robot train`` / ``evaluate``: checkpoints, resume, JSON output."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cortexsim.io import load_npz
from cortexsim.robot.cli import main
from robot_tiny import write_tiny_preset


@pytest.fixture
def preset(tmp_path):
    p = tmp_path / "tiny.toml"
    write_tiny_preset(p, n_units=10, n_steps=6, settle_time=1.5)
    return p


def test_train_checkpoint_resume_and_evaluate_json(preset, tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", str(preset), "--steps", "2", "--checkpoint-every", "1", "--out", str(run)]) == 0
    _, meta = load_npz(run / "checkpoint.npz")
    assert meta["trials_done"] == 2 and meta["kind"] == "trn"
    assert main(["train", "--resume", str(run), "--steps", "4"]) == 0
    resumed, meta = load_npz(run / "controller.npz")
    assert meta["trials_done"] == 4 and len(meta["trial_errors_px"]) == 4 and meta["steps"] == 4
    # The checkpoint carried the arm's state: the same as 4 trials in one go.
    assert main(["train", str(preset), "--steps", "4", "--out", str(tmp_path / "through")]) == 0
    through, meta_through = load_npz(tmp_path / "through" / "controller.npz")
    assert meta_through["trial_errors_px"] == meta["trial_errors_px"]
    assert sorted(through) == sorted(resumed)
    assert all(np.array_equal(through[k], resumed[k]) for k in through)
    capsys.readouterr()
    assert main(["evaluate", str(run / "controller.npz"), "--targets", "2", "--seed", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in ("mean_px", "median_px", "p90_px", "mean_mm"):
        assert isinstance(result[key], float) and result[key] >= 0
    assert result["n_targets"] == 2 and result["training_steps"] == 4


def test_errors_are_one_line_messages(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "missing.npz")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["train", "--resume", str(tmp_path)]) == 2
    assert "checkpoint" in capsys.readouterr().err
