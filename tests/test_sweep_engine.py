"""The sweep engine on a local Ray cluster: a tiny grid, one injected failure, resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cortexsim.presets import load_preset, with_overrides
from cortexsim.sweeps import parse_param, run_sweep
from cortexsim.sweeps.table import read_table
from cortexsim.sweeps.task import FAIL_ENV

ROOT = Path(__file__).resolve().parents[1]


def tiny_cfg() -> dict:
    return with_overrides(load_preset(ROOT / "scenes" / "phase_buckling.toml"),
                          **{"sheet.shape": [16, 16], "train.n_steps": 3000, "output.snapshot_every": 1000,
                             "output.checkpoint_every": 1000, "output.metrics_every": 3000,
                             "output.metrics_samples": 100})


def test_sweep_reports_a_failed_task_and_resume_reruns_only_it(tmp_path, monkeypatch):
    cfg = tiny_cfg()
    axes = [parse_param("features.z=1:5:3")]
    out = tmp_path / "sweep"
    monkeypatch.setenv(FAIL_ENV, "features.z=3__")
    first = run_sweep(cfg, axes, 1, out, num_cpus=2, progress=False)
    assert first.n_ran == 3
    status = {r["key"]: r["status"] for r in first.rows}
    assert status == {"features.z=1__seed=0": "complete", "features.z=3__seed=0": "failed",
                      "features.z=5__seed=0": "complete"}
    bad = [r for r in read_table(first.table) if r["status"] == "failed"]
    assert len(bad) == 1 and "InjectedFailure" in bad[0]["error"]
    assert (out / "failures" / "features.z=3__seed=0.txt").is_file()
    assert not first.ok
    started = {k: json.loads((out / "runs" / k / "run.json").read_text())["started"]
               for k in ("features.z=1__seed=0", "features.z=5__seed=0")}

    monkeypatch.delenv(FAIL_ENV)
    second = run_sweep(cfg, axes, 1, out, num_cpus=2, progress=False)
    assert second.n_ran == 1 and second.ok
    rows = read_table(second.table)
    keys = [r["key"] for r in rows]
    assert sorted(keys) == sorted(status) and len(keys) == len(set(keys)) == 3
    assert all(r["status"] == "complete" and r["error"] is None for r in rows)
    assert [r["features.z"] for r in rows] == [1, 3, 5]
    # the complete points were not rerun
    for k, t in started.items():
        assert json.loads((out / "runs" / k / "run.json").read_text())["started"] == t
    # the order parameter grows with the spread of z (all three are below s* = 4.04,
    # so this is the fluctuation amplitude, not buckling)
    z_rms = [r["z_rms"] for r in rows]
    assert z_rms[0] < z_rms[1] < z_rms[2]
    # a third run has nothing to do and starts no cluster
    third = run_sweep(cfg, axes, 1, out, num_cpus=2, progress=False)
    assert third.n_ran == 0 and third.ok


def test_sweep_folder_refuses_a_different_grid(tmp_path):
    from cortexsim.errors import ConfigError
    from cortexsim.sweeps.engine import write_manifest

    base = {"base_config": {"a": 1}, "axes": [], "seeds": [0], "task": "t:f", "table": "csv"}
    write_manifest(tmp_path, base)
    write_manifest(tmp_path, base)  # the same sweep: fine
    with pytest.raises(ConfigError, match="different sweep"):
        write_manifest(tmp_path, {**base, "seeds": [0, 1]})
