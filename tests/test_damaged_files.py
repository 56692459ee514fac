"""Damaged or foreign files in a run or sweep folder: one clear line, never a traceback."""

from __future__ import annotations

import json

import pytest

from cortexsim.cli import main
from cortexsim.errors import ConfigError
from cortexsim.runner import RunInterrupted, start_run
from cortexsim.sweeps.engine import read_manifest, resume_sweep

from test_runner import SMALL


def _interrupted_run(tmp_path):
    with pytest.raises(RunInterrupted):
        start_run(SMALL, tmp_path / "cut", progress=False, stop_after=4_000)
    return tmp_path / "cut"


def test_a_damaged_checkpoint_is_named_and_not_resumed(tmp_path, capsys):
    run = _interrupted_run(tmp_path)
    (run / "checkpoint.npz").write_bytes(b"PK\x03\x04 not a zip any more")
    assert main(["resume", str(run), "--quiet"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("[Taichi]")]
    assert len(err) == 1 and "checkpoint.npz" in err[0] and "damaged" in err[0]
    assert "Traceback" not in err[0]


@pytest.mark.parametrize("text, says", [
    ("{not json", "not a readable sweep manifest"),
    ("[]", "missing base_config"),
    ('{"base_config": {}, "axes": 3, "seeds": 1, "task": "x", "table": "csv"}', "axes a list"),
])
def test_a_damaged_sweep_manifest_is_named(tmp_path, text, says):
    (tmp_path / "sweep.json").write_text(text)
    with pytest.raises(ConfigError, match=says):
        read_manifest(tmp_path / "sweep.json")


@pytest.mark.parametrize("task", ["os:system", "subprocess:run", 42, "cortexsim.sweeps.task:no_such_task"])
def test_a_sweep_manifest_cannot_name_a_foreign_task(tmp_path, task):
    manifest = {"base_config": dict(SMALL), "axes": [{"path": "features.z", "values": [1.0]}],
                "seeds": [0], "task": task, "table": "csv"}
    (tmp_path / "sweep.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError, match="sweep.json: task"):
        resume_sweep(tmp_path, progress=False)
