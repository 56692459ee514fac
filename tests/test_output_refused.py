"""A full disk or a read-only folder: one clear line, exit 2, the last checkpoint intact and resumable.

The tests run as root, for whom a chmod'ed folder is still writable, so a
refused write is simulated at the one place output bytes meet the disk
(:func:`cortexsim.io.write_synced`): from the moment a given file exists (the
first checkpoint), every write raises the ``OSError`` the system would give
(ENOSPC for a full disk, EROFS for a read-only one).  The last test does it
for real, on a tiny tmpfs filled up and remounted read-only under a live
`cortexsim run` (slow; skipped where mounting is not allowed).
"""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomli_w

import cortexsim.io as cio
from cortexsim.cli import main
from cortexsim.io import OutputError, atomic_write_text, load_npz
from cortexsim.presets import validate_preset

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('output_refused')

RUN = {
    "experiment": {"name": "full", "seed": 4, "arch": "cpu"},
    "sheet": {"shape": [10, 10]},
    "features": {"q": 3.0, "z": 2.0},
    "train": {"n_steps": 40_000, "sigma": [3.0, 1.0], "epsilon": [0.2, 0.05]},
    "output": {"checkpoint_every": 10_000, "snapshot_every": 20_000, "metrics_every": 10_000,
               "metrics_samples": 100},
}
REASON = {errno.ENOSPC: "No space left on device", errno.EROFS: "Read-only file system"}


def refuse_writes(monkeypatch, once: Path, err: int) -> None:
    """Every output write fails with ``err`` from the moment ``once`` exists."""
    real = cio.write_synced

    def write(fh, data: bytes) -> None:
        if once.is_file():
            raise OSError(err, os.strerror(err))
        real(fh, data)

    monkeypatch.setattr(cio, "write_synced", write)


def one_error_line(err: str) -> str:
    """The one line on stderr (Taichi's start-up banner aside)."""
    lines = [line for line in err.strip().splitlines() if not line.startswith("[Taichi]")]
    assert len(lines) == 1 and lines[0].startswith("error: cannot write "), err
    assert "Traceback" not in err
    return lines[0]


def same_row(row: dict, ref: dict) -> bool:
    """The same order parameters (NaN equal to NaN), wall-clock and GPU columns aside."""
    keys = set(ref) - {"elapsed_s"}
    return keys <= set(row) and all(np.array_equal(row[k], ref[k], equal_nan=isinstance(ref[k], float))
                                    for k in keys)


def no_temporaries(folder: Path) -> None:
    assert not [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


@pytest.fixture(scope="module")
def preset(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("preset") / "full.toml"
    p.write_text(tomli_w.dumps(validate_preset(RUN)))
    return p


@pytest.fixture(scope="module")
def reference(preset, tmp_path_factory) -> dict[str, np.ndarray]:
    from cortexsim.presets import load_preset
    from cortexsim.runner import start_run

    return load_npz(start_run(load_preset(preset), tmp_path_factory.mktemp("ref") / "r", progress=False)
                    / "weights.npz")[0]


def test_a_refused_write_is_one_error_and_keeps_the_old_file(tmp_path, monkeypatch):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "old")
    refuse_writes(monkeypatch, p, errno.ENOSPC)
    with pytest.raises(OutputError) as err:
        atomic_write_text(p, "new")
    assert str(err.value) == f"cannot write {p}: No space left on device"
    assert err.value.errno == errno.ENOSPC and err.value.path == p
    assert p.read_text() == "old" and [x.name for x in tmp_path.iterdir()] == ["a.txt"]
    # refused before any temporary exists (here: a file where the folder should be)
    with pytest.raises(OutputError) as err:
        atomic_write_text(p / "b.txt", "x")
    assert str(err.value) == f"cannot write {p}: a file stands where this folder should be"


@pytest.mark.parametrize("err", [errno.ENOSPC, errno.EROFS], ids=["full-disk", "read-only"])
def test_run_and_resume_on_a_refusing_disk(preset, reference, tmp_path, monkeypatch, capsys, err):
    out = tmp_path / "run"
    refuse_writes(monkeypatch, out / "checkpoint.npz", err)
    assert main(["run", str(preset), "--out", str(out), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    arrays, meta = load_npz(out / "checkpoint.npz")  # intact and loadable
    assert meta["step"] == 10_000
    assert line == (f"error: cannot write {out / 'run.json'}: {REASON[err]}; the last checkpoint (step 10000) "
                    f"is intact; once the folder can be written, continue with: cortexsim resume {out}")
    # resuming while the disk still refuses: the same clear line, the checkpoint untouched
    assert main(["resume", str(out), "--quiet"]) == 2
    assert "the last checkpoint (step 10000) is intact" in one_error_line(capsys.readouterr().err)
    assert np.array_equal(load_npz(out / "checkpoint.npz")[0]["weights"], arrays["weights"])
    no_temporaries(out)
    monkeypatch.undo()  # room again
    assert main(["resume", str(out), "--quiet"]) == 0
    assert np.array_equal(load_npz(out / "weights.npz")[0]["weights"], reference["weights"])


def test_robot_training_on_a_full_disk(tmp_path, monkeypatch, capsys):
    from cortexsim.robot.controllers import load_settings
    from cortexsim.robot.controllers.training import train
    from robot_tiny import write_tiny_preset

    preset = write_tiny_preset(tmp_path / "robot.toml", n_units=8, n_steps=2, settle_time=0.3)
    ref = load_npz(train(load_settings(preset), 2, 3, tmp_path / "ref", checkpoint_every=100))
    out = tmp_path / "run"
    refuse_writes(monkeypatch, out / "checkpoint.npz", errno.ENOSPC)
    args = ["robot", "train", str(preset), "--steps", "2", "--seed", "3", "--out", str(out), "--checkpoint-every", "1"]
    assert main(args) == 2
    line = one_error_line(capsys.readouterr().err)
    assert line == (f"error: cannot write {out / 'checkpoint.npz'}: No space left on device; the last checkpoint "
                    f"(trial 1) is intact; once the folder can be written, continue with: "
                    f"cortexsim robot train --resume {out}")
    assert load_npz(out / "checkpoint.npz")[1]["trials_done"] == 1
    no_temporaries(out)
    monkeypatch.undo()
    assert main(["robot", "train", "--resume", str(out)]) == 0
    got = load_npz(out / "controller.npz")
    assert sorted(got[0]) == sorted(ref[0]) and all(np.array_equal(got[0][k], ref[0][k]) for k in ref[0])
    assert got[1]["trial_errors_px"] == ref[1]["trial_errors_px"]


def test_sweep_on_a_full_disk(preset, tmp_path, monkeypatch, capsys):
    """A task's run hits the full disk: its row carries the clear line (Ray workers run
    :func:`guarded` just so).  Then the driver's table write: exit 2, the old table intact.
    (In-process, without Ray: each point is run here as a worker would run it.)"""
    from cortexsim.presets import load_preset
    from cortexsim.sweeps import grid_points, parse_param
    from cortexsim.sweeps.table import read_table, write_table
    from cortexsim.sweeps.task import guarded, run_preset_point

    axis = "features.z=1:2:2"
    points = grid_points([parse_param(axis)], [RUN["experiment"]["seed"]])
    base = load_preset(preset)
    out = tmp_path / "sweep"
    first = out / "runs" / points[0].folder
    refuse_writes(monkeypatch, first / "checkpoint.npz", errno.ENOSPC)
    got = guarded(run_preset_point, base, points[0].as_overrides(), str(first), {"arch": "cpu"})
    assert got["error"].startswith(f"OutputError: cannot write {first / 'run.json'}: No space left on device; "
                                   "the last checkpoint (step 10000) is intact")
    monkeypatch.undo()
    rows = []
    for p in points:  # the rerun resumes the first point and runs the second
        got = guarded(run_preset_point, base, p.as_overrides(), str(out / "runs" / p.folder), {"arch": "cpu"})
        ref = run_preset_point(base, p.as_overrides(), str(tmp_path / "ref" / p.folder), {"arch": "cpu"})
        assert same_row(got["row"], ref)
        rows.append({"key": p.key, **dict(p.overrides), "seed": p.seed, "status": "complete", "error": "",
                     "run_dir": str(Path("runs") / p.folder), **got["row"]})
    table = write_table(out / "results.csv", rows, ["features.z"])
    before = table.read_bytes()

    refuse_writes(monkeypatch, out / "sweep.json", errno.ENOSPC)  # the disk fills after the manifest
    assert main(["sweep", str(preset), "--param", axis, "--out", str(out), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert line == (f"error: cannot write {table}: No space left on device; the table as last written and every "
                    f"finished run are intact; once the folder can be written, continue with: cortexsim sweep {out}")
    assert table.read_bytes() == before and len(read_table(table)) == 2
    no_temporaries(out)
    monkeypatch.undo()
    assert main(["sweep", str(out), "--quiet"]) == 0
    assert "2/2 points complete (0 run now)" in capsys.readouterr().out


def _can_mount_tmpfs(where: Path) -> bool:
    where.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(where)], capture_output=True)
    return r.returncode == 0


def _until(cond, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline
        time.sleep(0.01)


@pytest.mark.slow
def test_a_real_full_and_read_only_tmpfs(preset, tmp_path):
    """For real: a 4 MB tmpfs, filled up under a live `cortexsim run`, then remounted read-only
    under its resume; both stop with the one line, and a resume with room finishes identically."""
    mnt = tmp_path / "mnt"
    if os.geteuid() != 0 or not _can_mount_tmpfs(mnt):
        pytest.skip("cannot mount a tmpfs here (needs root and CAP_SYS_ADMIN)")
    big = preset.with_name("big.toml")  # long enough to be caught mid-run
    big.write_text(tomli_w.dumps(validate_preset({**RUN, "train": {**RUN["train"], "n_steps": 400_000}})))
    out = mnt / "run"
    cmd = [sys.executable, "-m", "cortexsim.cli"]
    proc = None
    try:
        proc = subprocess.Popen([*cmd, "run", str(big), "--out", str(out), "--quiet"], stderr=subprocess.PIPE,
                                stdout=subprocess.DEVNULL, text=True)
        _until(lambda: (out / "checkpoint.npz").is_file())
        ballast = mnt / "ballast"
        with open(ballast, "wb") as fh:  # fill the disk to the last byte
            try:
                while True:
                    fh.write(b"\0" * 65536)
                    fh.flush()
            except OSError as exc:
                assert exc.errno == errno.ENOSPC
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2
        assert "No space left on device; the last checkpoint (step " in one_error_line(err)
        step = load_npz(out / "checkpoint.npz")[1]["step"]
        ballast.unlink()

        proc = subprocess.Popen([*cmd, "resume", str(out), "--quiet"], stderr=subprocess.PIPE,
                                stdout=subprocess.DEVNULL, text=True)
        _until(lambda: json.loads((out / "run.json").read_text())["step"] > step + 20_000)
        while subprocess.run(["mount", "-o", "remount,ro", str(mnt)], capture_output=True).returncode != 0:
            time.sleep(0.01)  # busy while a file is open for writing: try again between writes
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2
        assert "Read-only file system; the last checkpoint (step " in one_error_line(err)
        subprocess.run(["mount", "-o", "remount,rw", str(mnt)], check=True)
        r = subprocess.run([*cmd, "resume", str(out), "--quiet"], capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        full = load_npz(out / "weights.npz")[0]["weights"]
        from cortexsim.presets import load_preset
        from cortexsim.runner import start_run

        ref = load_npz(start_run(load_preset(big), tmp_path / "ref", progress=False) / "weights.npz")[0]
        assert np.array_equal(full, ref["weights"])
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.communicate()
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)
