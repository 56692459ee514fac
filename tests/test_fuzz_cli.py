"""Fuzz of the command line — every bad option value exits 2 with one line.

``cortexsim.cli.main`` runs in-process with a bad value for each option of
run, resume, sweep, analyse, compare and robot train/evaluate/demo (not
numbers, negative, zero, NaN, inf, huge, missing files, folders, files of the
wrong kind).  Each must exit with status 2 and print one error line on
stderr (argparse adds its usage lines) and no traceback, before any long work
starts: every case is invalid, and where the other arguments must be valid
they name tiny presets (a 4x4 sheet of 10 steps), so a missed check costs
seconds, not a training run.  Hypothesis then throws random text at the
numeric options.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cortexsim.cli import main
from cortexsim.io import atomic_save_npz
from fuzz_support import CASES, report_cases

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('fuzz_cli')

report = pytest.fixture(scope="module", autouse=True)(report_cases)

TINY = """
[experiment]
name = "tiny"
[sheet]
shape = [4, 4]
[train]
n_steps = 10
sigma = [2.0, 1.0]
[output]
checkpoint_every = 10
snapshot_every = 10
metrics_every = 10
metrics_samples = 10
"""
BAD_INTS = ["abc", "-1", "nan", "1e300", str(10 ** 30), ""]
BAD_FLOATS = ["abc", "-1", "0", "nan", "inf", "-inf", "1e300", ""]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Bad and tiny inputs, made once: name -> path."""
    d = tmp_path_factory.mktemp("cli")
    f = {"dir": d / "folder", "tiny": d / "tiny.toml", "missing": d / "missing.toml",
         "binary": d / "binary.toml", "nan": d / "nan.toml", "huge_sheet": d / "huge.toml",
         "file": d / "a_file", "junk_npz": d / "junk.npz", "run_junk": d / "run_junk",
         "run_list": d / "run_list", "map": d / "run" / "weights.npz"}
    f["dir"].mkdir()
    f["tiny"].write_text(TINY)
    f["binary"].write_bytes(b"[sheet]\nshape = [4, 4]\n\xff\xfe\x00garbage")
    f["nan"].write_text(TINY.replace("n_steps = 10", "n_steps = 10\ntruncate = nan"))
    f["huge_sheet"].write_text(TINY.replace("[4, 4]", "[200000, 200000]"))
    f["file"].write_text("not a folder\n")
    f["junk_npz"].write_bytes(b"PK\x03\x04 this is no zip")
    for name, record in (("run_junk", "{not json"), ("run_list", "[]")):
        f[name].mkdir()
        (f[name] / "config.toml").write_text(TINY)
        (f[name] / "run.json").write_text(record)
    # a finished map's weights: what `cortexsim run` leaves in runs/<name>/weights.npz
    f["map"].parent.mkdir()
    atomic_save_npz(f["map"], meta={"step": 10}, weights=np.zeros((4, 4, 5), np.float32))
    (f["map"].parent / "run.json").write_text('{"status": "complete", "step": 10}')
    return {k: str(v) for k, v in f.items()}


def run_cli(argv: list[str], capsys) -> tuple[int, str]:
    CASES["cli"] += 1
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    return rc, capsys.readouterr().err


def assert_one_line_error(argv: list[str], capsys) -> str:
    rc, err = run_cli(argv, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err, f"{argv}: {err}"
    errors = [ln for ln in lines if ln.startswith("error:") or ": error:" in ln]
    assert rc == 2 and len(errors) == 1, f"{argv}: exit {rc}, stderr {err!r}"
    if not lines[0].startswith("usage:"):  # our own messages: that one line and nothing else
        assert len(lines) == 1, f"{argv}: {err!r}"
    return errors[0]


def cases(files: dict[str, str]) -> list[list[str]]:
    """Every bad command line (built from the fixture's files)."""
    f, out = files, files["dir"] + "/new_out"
    tiny = ["run", f["tiny"], "--out", out]
    c = [["run", f[k]] for k in ("missing", "dir", "binary", "nan", "huge_sheet", "file")]
    c += [tiny + ["--steps", v] for v in BAD_INTS + ["0"]] + [tiny + ["--seed", v] for v in BAD_INTS]
    c += [tiny + ["--arch", "tpu"], ["run", f["tiny"], "--out", f["file"]],
          ["run", f["tiny"], "--out", f["file"] + "/sub"], ["run", f["tiny"], "--out", f["run_junk"]]]
    c += [["resume", f[k]] for k in ("missing", "file", "dir", "run_junk", "run_list")]
    c += [["resume", f["run_junk"], "--arch", "tpu"]]
    sweep = ["sweep", f["tiny"], "--out", out]
    c += [["sweep", f[k], "--param", "features.z=1:2:2"] for k in ("missing", "binary", "nan", "dir")]
    c += [sweep] + [sweep + ["--param", p] for p in (
        "nofield", "features.z", "features.z=", "features.z=a:b:3", "features.z=1:2", "features.z=0:1:0",
        "features.z=0:1:-3", "features.z=nan:1:3", "features.zz=1,2", "features.z=-1,2",
        f"features.z=0:1:{10 ** 12}", "train.n_steps=1.5,2")]
    ok = sweep + ["--param", "features.z=1:2:2"]
    c += [ok + ["--seeds", v] for v in BAD_INTS + ["0", "1000000000"]]
    c += [ok + ["--num-cpus", v] for v in BAD_INTS + ["0"]]
    c += [ok + ["--gpus-per-task", v] for v in BAD_FLOATS]
    c += [ok + ["--table", "xls"], ["sweep", f["tiny"], "--param", "features.z=1:2:2", "--out", f["file"]]]
    c += [["analyse", f[k]] for k in ("missing", "file", "dir", "run_junk", "run_list")]
    c += [["analyse", files["map"].rsplit("/", 1)[0], "--out", f["file"]], ["compare", f["missing"]]]
    c += [["compare"], ["compare", f["dir"], f["run_list"]]]
    train = ["robot", "train", "dls", "--out", out]
    c += [["robot", "train", f[k]] for k in ("missing", "dir", "binary", "tiny", "file")]
    c += [["robot", "train", "nosuchkind"], ["robot", "train"], ["robot", "train", "dls", "--out", f["file"]]]
    c += [train + ["--steps", v] for v in BAD_INTS] + [train + ["--seed", v] for v in BAD_INTS]
    c += [train + ["--checkpoint-every", v] for v in BAD_INTS + ["0"]]
    c += [["robot", "train", "--resume", f[k]] for k in ("missing", "file", "dir")]
    ev = ["robot", "evaluate", "dls"]
    c += [["robot", "evaluate", f[k]] for k in ("missing", "dir", "binary", "tiny", "junk_npz", "map", "file")]
    c += [["robot", "evaluate", f["dir"] + "/none.npz"]]
    c += [ev + ["--targets", v] for v in BAD_INTS + ["0"]] + [ev + ["--seed", v] for v in BAD_INTS]
    c += [ev + ["--average", v] for v in BAD_INTS + ["0"]]
    demo = ["robot", "demo", "--out", out + ".png"]
    c += [["robot", "demo", "--preset", f[k]] for k in ("missing", "dir", "binary", "tiny", "file")]
    c += [demo + ["--moves", v] for v in BAD_INTS + ["0"]] + [demo + ["--move-time", v] for v in BAD_FLOATS]
    c += [demo + ["--fps", v] for v in BAD_INTS + ["0"]] + [demo + ["--seed", v] for v in BAD_INTS]
    c += [["robot", "demo", "--out", f[k]] for k in ("file", "dir")]
    c += [["robot", "demo", "--out", f["dir"] + "/x.txt"], ["robot", "demo", "--out", f["file"] + "/x.png"]]
    c += [["nosuchcommand"], [], ["run"], ["robot"], ["robot", "demo", "--moves"]]
    return c


def test_every_bad_command_line_is_one_error_line(files, capsys):
    tried = cases(files)
    assert len(tried) > 150
    for argv in tried:
        assert_one_line_error(argv, capsys)


def test_messages_say_what_is_wrong(files, capsys):
    """The known tracebacks of the issue, now one line each."""
    f = files
    assert "not UTF-8" in assert_one_line_error(["run", f["binary"]], capsys)
    assert "not UTF-8" in assert_one_line_error(["robot", "evaluate", f["binary"]], capsys)
    assert "not UTF-8" in assert_one_line_error(["robot", "train", f["binary"]], capsys)
    msg = assert_one_line_error(["run", f["huge_sheet"]], capsys)
    assert "sheet.shape" in msg and "200000 x 200000 units x 5 dims needs" in msg and "this machine has" in msg
    msg = assert_one_line_error(["robot", "evaluate", f["map"]], capsys)
    assert "a map's weights" in msg and "not a controller file" in msg
    assert "--move-time" in assert_one_line_error(["robot", "demo", "--move-time", "nan"], capsys)
    assert "is a file" in assert_one_line_error(["run", f["tiny"], "--out", f["file"]], capsys)


NUMERIC_OPTIONS = [  # (argv before the value, the option, is its value valid?)
    (["run", "{tiny}", "--out", "{out}"], "--steps", lambda v: 1 <= int(v) < 2 ** 63),
    (["run", "{tiny}", "--out", "{out}"], "--seed", lambda v: 0 <= int(v) < 2 ** 63),
    (["robot", "demo", "--out", "{out}.png"], "--moves", lambda v: 1 <= int(v) <= 10_000),
    (["robot", "demo", "--out", "{out}.png"], "--move-time", lambda v: 0 < float(v) <= 60),
    (["robot", "demo", "--out", "{out}.png"], "--fps", lambda v: 1 <= int(v) <= 240),
    (["robot", "evaluate", "dls"], "--targets", lambda v: 1 <= int(v) <= 1_000_000),
]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(NUMERIC_OPTIONS), st.text(max_size=12) | st.floats().map(repr) | st.integers().map(str))
def test_random_text_in_numeric_options(files, capsys, option, value):
    prefix, name, valid = option
    try:
        ok = valid(value)
    except (ValueError, OverflowError):
        ok = False
    assume(not ok)  # a valid value would start a run
    argv = [a.format(tiny=files["tiny"], out=files["dir"] + "/h") for a in prefix] + [f"{name}={value}"]
    assert_one_line_error(argv, capsys)
