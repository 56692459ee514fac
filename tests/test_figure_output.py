"""The figure scripts' one output rule (cortexsim.viz.figure_output) and the long-drift store."""

from __future__ import annotations

import ast
import json
import multiprocessing as mp
import subprocess
import sys
from pathlib import Path

import pytest

from cortexsim.robot.experiments.drift_store import DriftStore, RunKey, open_store, parse
from cortexsim.viz import figure_output as fo

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "figures"
SCRIPTS = sorted(p for p in FIGURES.glob("*.py") if p.name != "make_all.py")


def _figure():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    return fig


def test_save_writes_the_picture_and_its_record(tmp_path):
    png, rec = fo.save(_figure(), "fig9_demo", {"config": {"n": 3}, "seed": 7, "arch": "cpu", "value": 1.5},
                       tmp_path / "out")
    assert png == tmp_path / "out" / "fig9_demo.png" and png.read_bytes()[:4] == b"\x89PNG"
    data = json.loads(rec.read_text())
    assert rec.name == "fig9_demo.json"
    assert data["figure"] == "fig9_demo" and data["image"] == "fig9_demo.png"
    assert data["config"] == {"n": 3} and data["seed"] == 7 and data["value"] == 1.5
    assert data["backend"]["arch"] == "cpu" and "matplotlib" in data["backend"]
    assert {"cortexsim", "numpy", "matplotlib"} <= set(data["versions"])
    assert fo.load("fig9_demo", tmp_path / "out") == data
    assert fo.load("fig9_other", tmp_path / "out") is None
    assert not list((tmp_path / "out").glob(".*.tmp"))     # no temporaries left


def test_a_record_needs_config_and_seed(tmp_path):
    with pytest.raises(ValueError, match="seed"):
        fo.save(_figure(), "fig9_demo", {"config": {}}, tmp_path)
    assert not list(tmp_path.iterdir())     # nothing written


def test_a_failed_drawing_writes_nothing(tmp_path):
    class Broken:
        def savefig(self, *a, **k):
            raise RuntimeError("cannot draw")

    with pytest.raises(RuntimeError):
        fo.save(Broken(), "fig9_demo", {"config": None, "seed": None}, tmp_path, close=False)
    assert not list(tmp_path.iterdir())


def test_parser_and_folders(tmp_path):
    script = FIGURES / "fig2_mouse.py"
    ap = fo.figure_parser(script, "Title line.\n\nmore", "tiny")
    args = ap.parse_args([])
    assert args.out == FIGURES / "output" and args.quick is False
    args = ap.parse_args(["--out", str(tmp_path), "--quick"])
    assert args.out == tmp_path and args.quick
    args = ap.parse_args(["--quick"])       # a smoke run never writes over the published figures
    assert args.out == fo.quick_dir(script) and FIGURES not in args.out.parents
    assert fo.figure_name(script) == "fig2_mouse"
    assert fo.work_dir(script, tmp_path, quick=False) == ROOT / "runs" / "fig2_mouse"
    assert fo.work_dir(script, tmp_path, quick=True) == tmp_path / "work" / "fig2_mouse"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_scripts_use_the_installed_package_and_the_output_rule(script):
    src = script.read_text()
    tree = ast.parse(src)
    assert "sys.path" not in src, "import the installed package, do not edit sys.path"
    assert "figure_parser" in src and "save(" in src, "use cortexsim.viz.figure_output"
    assert '"output"' not in src, "write into --out, not a fixed folder"
    assert ast.get_docstring(tree), "say what the figure shows"


def test_make_all_lists_every_script_once_in_the_quick_pass():
    import importlib.util   # make_all is a script: loaded by its path

    spec = importlib.util.spec_from_file_location("make_all", FIGURES / "make_all.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_all"] = mod       # its dataclasses look their module up
    try:
        spec.loader.exec_module(mod)
    finally:
        del sys.modules["make_all"]
    quick = [r.name for r, _ in mod.plan(True, False, None)]
    assert sorted(quick) == sorted(p.stem for p in SCRIPTS) and len(set(quick)) == len(quick)
    assert all(r.script.is_file() for r in mod.FIGURES)
    order = [r.name for r in mod.FIGURES]
    # a figure that draws another's results runs after it
    assert order.index("fig11_long_drift") < order.index("fig11_positioning_error") < order.index("fig_kohonen_control")
    assert order.index("fig5_phase_transition") < order.index("fig5_hierarchy_images")


# --------------------------------------------------------------- the drift store

def _run(value: float) -> dict:
    return {"coarse_px": [value, value], "final_px": [value / 10, value / 10], "time_s": [1.0, 2.0]}


def test_store_keys_are_structured(tmp_path):
    store = open_store(tmp_path)
    key = RunKey("slow", 480, "preset", "reachable")
    store.put(key, "frozen", 1, _run(3.0), winners={"distinct_winners": 5})
    store.put(key, "frozen", 0, _run(2.0))
    store.put(RunKey("none", 240, "preset"), "frozen", 0, _run(1.0))
    store.put(key, "frozen", 1, _run(4.0))            # replaces seed 1
    again = DriftStore(store.path)
    assert again.keys() == [key, RunKey("none", 240, "preset")]
    runs = again.runs(key)
    assert list(runs) == ["frozen"] and list(runs["frozen"]) == [0, 1]
    assert runs["frozen"][1]["coarse_px"] == [4.0, 4.0]
    assert [k for k, _ in again.select(corrections="preset", targets="nominal")] == [RunKey("none", 240, "preset")]
    assert again.has(key, "frozen", 0) and not again.has(key, "learning", 0)
    assert again.winners == [{"seed": 1, "moves": 480, "stats": {"distinct_winners": 5}}]
    raw = json.loads(store.path.read_text())
    assert raw["format"] == 2 and {"condition", "moves", "corrections", "targets", "mode", "seed", "run"} \
        == set(raw["records"][0])


def test_store_reads_the_layout_with_string_keys():
    legacy = {"runs": {"ou": {"frozen": {"0": {**_run(1.0), "summary": {}}}},
                       "slow@480/c=preset/t=reachable": {"frozen": {"2": _run(2.0)}}},
              "winners": {"0@120": {"n": 1}}}
    records, winners = parse(legacy)
    assert [RunKey.from_record(r) for r in records] == [RunKey("ou", 120, "3", "nominal"),
                                                        RunKey("slow", 480, "preset", "reachable")]
    assert records[1]["seed"] == 2 and "summary" not in records[0]["run"]
    assert winners == [{"seed": 0, "moves": 120, "stats": {"n": 1}}]


def _put_many(path: str, seed: int) -> None:
    store = DriftStore(path)
    for i in range(5):
        store.put(RunKey("ou"), f"mode{i}", seed, _run(float(i)))


def test_processes_writing_one_store_keep_each_others_runs(tmp_path):
    path = str(tmp_path / "store.json")
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_put_many, args=(path, s)) for s in range(3)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    runs = DriftStore(path).runs(RunKey("ou"))
    assert sorted(runs) == [f"mode{i}" for i in range(5)]
    assert all(sorted(seeds) == [0, 1, 2] for seeds in runs.values())


def test_the_published_long_drift_numbers_come_from_the_store():
    """The README's long-drift headline, recomputed from the committed store."""
    from cortexsim.robot.experiments import drift

    store = open_store(FIGURES / "output")
    if not store.records:
        pytest.skip("no committed long-drift runs")
    rows = drift.table(store)
    theta = drift.find(rows, drift.HEADLINE, "learning theta only + shared offset")
    frozen = drift.find(rows, drift.HEADLINE, "frozen")
    assert theta["seeds"] == [0, 1, 2, 3, 4]
    per_seed = [round(theta["per_seed"][str(s)]["final_second_half"], 2) for s in range(5)]
    assert per_seed == [0.70, 1.00, 0.83, 2.17, 0.93]
    assert round(theta["mean"]["final_second_half"], 2) == 1.13
    assert round(frozen["mean"]["final_second_half"], 2) == 1.69
    assert (round(theta["mean"]["coarse_first_half"], 1), round(theta["mean"]["coarse_second_half"], 1)) == (10.9, 11.0)


@pytest.mark.slow
def test_the_quick_pass_of_every_figure(tmp_path):
    """``python figures/make_all.py --quick``: every script runs with tiny sizes (a few minutes on 2 cores)."""
    out = tmp_path / "figures"
    r = subprocess.run([sys.executable, str(FIGURES / "make_all.py"), "--quick", "--out", str(out)],
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    pngs = sorted(p.stem for p in out.glob("*.png"))
    assert pngs and all((out / f"{n}.json").is_file() for n in pngs)
    for script in SCRIPTS:
        assert any(n == script.stem or n.startswith(script.stem + "_") for n in pngs), script.stem
