"""Nothing lost under a hard kill: SIGKILL a real `cortexsim run`, `sweep` and `robot train`
after a checkpoint, resume, and get bit for bit what an uninterrupted run gives.

Each command runs in a subprocess of its own session; only its main process is
killed (as the OOM killer or `kill -9 PID` would), and whatever it leaves
behind (a sweep's Ray processes) is killed after the test.  The sweep's test
is marked slow (two Ray start-ups).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import pytest
import tomli_w

from cortexsim.io import LOCK_NAME, FolderBusy, folder_lock, load_npz
from cortexsim.presets import load_preset, validate_preset, with_overrides

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('kill_resume')

ROOT = Path(__file__).resolve().parents[1]
# A tiny sheet trained long enough (a few seconds) to be killed mid-run, checkpointing often.
RUN = {
    "experiment": {"name": "kill", "seed": 5, "arch": "cpu"},
    "sheet": {"shape": [12, 12]},
    "features": {"q": 3.0, "z": 2.0},
    "train": {"n_steps": 400_000, "sigma": [4.0, 1.0], "epsilon": [0.2, 0.05]},
    "output": {"checkpoint_every": 20_000, "snapshot_every": 50_000, "metrics_every": 40_000,
               "metrics_samples": 200},
}


def cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cortexsim.cli", *args], capture_output=True, text=True,
                          timeout=300, **kw)


@contextmanager
def killed_when(args: list[str], ready: Callable[[], bool], timeout: float = 120.0) -> Iterator[None]:
    """Start ``cortexsim ARGS``, SIGKILL its main process as soon as ``ready()``, then run the
    body; afterwards kill whatever it left in its session (a sweep's Ray processes)."""
    err = tempfile.TemporaryFile("w+")  # a file, not a pipe: a chatty child never blocks on it
    proc = subprocess.Popen([sys.executable, "-m", "cortexsim.cli", *args], stdout=subprocess.DEVNULL,
                            stderr=err, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + timeout
        while not ready():
            if proc.poll() is not None:
                err.seek(0)
                pytest.fail(f"ended before the kill (rc {proc.returncode}): {err.read()}")
            assert time.monotonic() < deadline, "no checkpoint in time"
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        assert proc.returncode == -signal.SIGKILL
        yield
    finally:
        with suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        err.close()


def json_field(path: Path, key: str, default=None):
    """A field of a JSON file written atomically (so never half-written), or ``default``."""
    return json.loads(path.read_text()).get(key, default) if path.is_file() else default


def half_written(*paths: Path) -> None:
    """Leave the temporaries that a kill in the middle of writing these files would leave."""
    for p in paths:
        (p.parent / f".{p.name}.k1ll3d_x.tmp").write_bytes(b"PK\x03\x04 half")


def assert_same_npz(a: Path, b: Path) -> None:
    arrays_a, _ = load_npz(a)
    arrays_b, _ = load_npz(b)
    assert sorted(arrays_a) == sorted(arrays_b), (a, b)
    for k in arrays_a:
        assert np.array_equal(arrays_a[k], arrays_b[k]), (b, k)


def metric_rows(run: Path) -> list[list[str]]:
    """metrics.csv without its wall-clock column."""
    lines = (run / "metrics.csv").read_text().strip().splitlines()
    return [line.split(",")[:-1] for line in lines]


def assert_same_run(ref: Path, run: Path) -> None:
    """Same final weights, checkpoint, snapshots and metrics history (no duplicated rows)."""
    for name in ("weights.npz", "checkpoint.npz"):
        assert_same_npz(ref / name, run / name)
    snaps = sorted(p.name for p in (ref / "snapshots").iterdir())
    assert snaps == sorted(p.name for p in (run / "snapshots").iterdir())
    for s in snaps:
        assert_same_npz(ref / "snapshots" / s, run / "snapshots" / s)
    assert metric_rows(ref) == metric_rows(run)
    assert json_field(run / "run.json", "status") == "complete"
    assert not list(run.rglob("*.tmp")), "temporaries of the kill left behind"


@pytest.fixture(scope="module")
def run_preset(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("preset") / "kill.toml"
    p.write_text(tomli_w.dumps(validate_preset(RUN)))
    return p


def test_sigkilled_run_resumes_bit_identically(run_preset, tmp_path):
    from cortexsim.runner import start_run

    ref = start_run(load_preset(run_preset), tmp_path / "ref", progress=False)
    cut = tmp_path / "cut"
    # past a checkpoint, a metrics row and a snapshot, well before the end
    with killed_when(["run", str(run_preset), "--out", str(cut), "--quiet"],
                     lambda: json_field(cut / "run.json", "step", 0) >= 60_000):
        info = json.loads((cut / "run.json").read_text())
        assert info["status"] == "running" and info["step"] < RUN["train"]["n_steps"]
        assert load_npz(cut / "checkpoint.npz")[1]["step"] >= 60_000
        half_written(cut / "checkpoint.npz", cut / "snapshots" / "weights_000200000.npz")
        r = cli("resume", str(cut), "--quiet")
    assert r.returncode == 0, r.stderr
    assert_same_run(ref, cut)


def test_sigkilled_robot_training_resumes_bit_identically(tmp_path):
    from cortexsim.robot.controllers import load_settings
    from cortexsim.robot.controllers.training import train
    from robot_tiny import write_tiny_preset

    preset = write_tiny_preset(tmp_path / "robot.toml", n_units=8, n_steps=8, settle_time=0.3)
    ref = train(load_settings(preset), 8, 3, tmp_path / "ref", checkpoint_every=100)
    cut = tmp_path / "cut"

    def trials_done() -> int:
        ckpt = cut / "checkpoint.npz"
        return int(load_npz(ckpt)[1]["trials_done"]) if ckpt.is_file() else 0

    # early, so that a busy machine cannot let it finish before the kill
    with killed_when(["robot", "train", str(preset), "--steps", "8", "--seed", "3", "--out", str(cut),
                      "--checkpoint-every", "1"], lambda: trials_done() >= 1):
        assert not (cut / "controller.npz").exists()
        half_written(cut / "checkpoint.npz")
        r = cli("robot", "train", "--resume", str(cut))
    assert r.returncode == 0, r.stderr
    assert_same_npz(ref, cut / "controller.npz")
    a, b = load_npz(ref)[1], load_npz(cut / "controller.npz")[1]
    assert a["trial_errors_px"] == b["trial_errors_px"] and b["trials_done"] == 8
    assert not list(cut.glob("*.tmp"))


def sweep_preset(path: Path) -> Path:
    cfg = with_overrides(load_preset(ROOT / "scenes" / "phase_buckling.toml"),
                         **{"sheet.shape": [12, 12], "train.n_steps": 300_000, "output.checkpoint_every": 20_000,
                            "output.snapshot_every": 100_000, "output.metrics_every": 150_000,
                            "output.metrics_samples": 100})
    path.write_text(tomli_w.dumps(cfg))
    return path


def same_cell(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


@pytest.mark.slow  # two Ray start-ups: 20 s on an idle 2-core machine, twice that on a busy one
def test_sigkilled_sweep_resumes_bit_identically(tmp_path):
    """Killed with one point in the table and the next one mid-run: the rerun keeps the first,
    resumes the second from its checkpoint, and both equal runs that went through."""
    from cortexsim.sweeps import parse_param
    from cortexsim.sweeps.grid import grid_points
    from cortexsim.sweeps.table import read_table
    from cortexsim.sweeps.task import run_preset_point

    preset = sweep_preset(tmp_path / "sweep.toml")
    out = tmp_path / "sweep"
    points = grid_points([parse_param("features.z=1:3:2")], [0])

    def second_point_running() -> bool:
        table = out / "results.csv"
        rows = table.read_text().strip().splitlines() if table.is_file() else []
        return len(rows) == 2 and any((out / "runs" / p.folder / "checkpoint.npz").is_file()
                                      and json_field(out / "runs" / p.folder / "run.json", "status") == "running"
                                      for p in points)

    with killed_when(["sweep", str(preset), "--param", "features.z=1:3:2", "--num-cpus", "1", "--out", str(out),
                      "--quiet"], second_point_running):
        started = {p.key: json_field(out / "runs" / p.folder / "run.json", "started") for p in points}
        r = cli("sweep", str(out), "--num-cpus", "1", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "2/2 points complete (1 run now)" in r.stdout
    rows = {row["key"]: row for row in read_table(out / "results.csv")}
    assert sorted(rows) == sorted(p.key for p in points)
    base = load_preset(preset)
    for p in points:
        ref_dir = tmp_path / "ref" / p.folder
        ref = run_preset_point(base, p.as_overrides(), str(ref_dir), {"arch": "cpu"})
        run = out / "runs" / p.folder
        assert_same_run(ref_dir, run)
        assert json_field(run / "run.json", "started") == started[p.key]  # resumed, not restarted
        row = rows[p.key]
        assert row["status"] == "complete"
        for k, v in ref.items():
            if k != "elapsed_s":
                assert same_cell(row[k], v), (p.key, k, row[k], v)


def test_a_live_writer_blocks_the_folder_and_a_killed_one_does_not(tmp_path):
    """The folder lock is what keeps an orphaned worker and a resume apart; SIGKILL frees it."""
    (tmp_path / "config.toml").write_text(tomli_w.dumps(validate_preset(RUN)))  # a run folder, for resume
    (tmp_path / "run.json").write_text(json.dumps({"status": "running", "step": 0}))
    code = ("import sys, time; from cortexsim.io import folder_lock\n"
            "with folder_lock(sys.argv[1]):\n    print('held', flush=True); time.sleep(60)\n")
    holder = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        t0 = time.monotonic()
        with pytest.raises(FolderBusy, match="another process"):
            with folder_lock(tmp_path, wait_s=0.3):
                pass
        assert time.monotonic() - t0 >= 0.3
        r = cli("resume", str(tmp_path))
        assert r.returncode == 2 and r.stderr.count("\n") == 1
        assert "another process is writing in this folder" in r.stderr
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    with folder_lock(tmp_path):      # the kernel dropped the dead holder's lock
        with folder_lock(tmp_path):  # and the lock is re-entrant within a process
            pass
    assert (tmp_path / LOCK_NAME).is_file()
