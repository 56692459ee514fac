"""``robot/experiments/positioning_tail.py``: the issue-16 part-0 evaluation, as a smoke run and its table."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.robot.cli import main as robot_main
from cortexsim.robot.experiments import positioning_tail as tail
from robot_tiny import write_tiny_preset


@pytest.mark.slow   # MuJoCo with cameras: a tiny training and 2 reaches per variant, minutes on 2 shared cores
def test_quick_run_evaluates_every_variant_on_the_same_targets_and_reuses_its_files(tmp_path, capsys):
    preset = write_tiny_preset(tmp_path / "tiny.toml", n_units=10, n_steps=4, settle_time=1.5)
    assert robot_main(["train", str(preset), "--steps", "2", "--out", str(tmp_path / "s0")]) == 0
    out = tmp_path / "tail"
    args = ["--controller", str(tmp_path / "s0" / "controller.npz"), "--quick", "--out", str(out),
            "--variants", "baseline", "secant_box"]
    assert tail.main(args) == 0
    files = sorted(out.glob("*.json"))
    assert [f.name for f in files] == ["s0_baseline_t31337_n2.json", "s0_secant_box_t31337_n2.json"]
    runs = [json.loads(f.read_text()) for f in files]
    assert all(r["n_targets"] == 2 and len(r["errors_px"]) == 2 for r in runs)
    assert runs[1]["overrides"] == {"correction_update": "secant", "correction_box": True}
    printed = capsys.readouterr().out
    assert "| secant_box |" in printed and "| baseline |" in printed
    stamp = [f.stat().st_mtime_ns for f in files]
    assert tail.main(args) == 0                        # cached: nothing re-simulated
    assert [f.stat().st_mtime_ns for f in files] == stamp


def test_pooled_statistics_match_numpy_over_the_concatenated_runs():
    a = {"errors_px": [1.0, 2.0, float("nan")], "errors_mm": [3.0, 4.0, 50.0]}
    b = {"errors_px": [0.5, 8.0], "errors_mm": [1.0, 20.0]}
    s = tail.pooled([a, b])
    seen = np.array([1.0, 2.0, 0.5, 8.0])
    assert s["mean_px"] == pytest.approx(seen.mean()) and s["p90_px"] == pytest.approx(np.percentile(seen, 90))
    assert s["mean_mm"] == pytest.approx(np.mean([3, 4, 50, 1, 20])) and s["lost"] == 1 and s["n"] == 5
    text = tail.table({("s0", "baseline"): a, ("s1", "baseline"): b})
    assert "(1 lost)" in text and text.count("\n") == 2


def test_an_unknown_variant_is_refused_naming_the_field(tmp_path):
    with pytest.raises(ConfigError) as err:
        tail.run({"s0": tmp_path / "none.npz"}, ["broyden"], 2, 1, tmp_path)
    assert "variants" in str(err.value) and "secant_box" in str(err.value)
