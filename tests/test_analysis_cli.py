"""``cortexsim analyse`` / ``cortexsim compare`` on tiny real runs (16x16 sheet, 4000 steps)."""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cortexsim.analysis import REFERENCES, analyse_map, maps_from_weights, scalar_stats
from cortexsim.analysis.cli import main, register
from cortexsim.errors import ConfigError, CortexsimError
from cortexsim.presets import load_preset, with_overrides
from cortexsim.runner import RunInterrupted, start_run

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('analysis_cli')

PRESET = Path(__file__).resolve().parents[1] / "scenes" / "v1_orientation_ocularity.toml"


def tiny_config(seed: int) -> dict:
    return with_overrides(load_preset(PRESET), **{
        "sheet.shape": [16, 16], "train.n_steps": 4000, "train.sigma": [4.0, 1.0], "experiment.seed": seed,
        "output.checkpoint_every": 2000, "output.snapshot_every": 2000, "output.metrics_every": 2000,
        "output.metrics_samples": 200})


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> list[Path]:
    """Two finished tiny runs (seeds 1 and 2)."""
    root = tmp_path_factory.mktemp("runs")
    return [start_run(tiny_config(s), root / f"seed{s}", progress=False) for s in (1, 2)]


def parse(argv: list[str]) -> argparse.Namespace:
    """Parse as the main `cortexsim` CLI would after calling ``register``."""
    parser = argparse.ArgumentParser(prog="cortexsim")
    register(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def weights_of(run: Path) -> np.ndarray:
    return np.load(run / "weights.npz")["weights"]


def test_analyse_writes_stats_equal_to_analyse_map(runs, tmp_path):
    run, out = runs[0], tmp_path / "an"
    args = parse(["analyse", str(run), "--out", str(out)])
    assert args.func(args) == 0
    doc = json.loads((out / "stats.json").read_text())
    field, od = maps_from_weights(weights_of(run))
    expected = json.loads(json.dumps(analyse_map(field, od, periodic=True)))
    got = {k: v for k, v in doc["stats"].items() if k != "retinotopy"}
    assert got == {k: v for k, v in expected.items() if k != "retinotopy"}

    with open(out / "stats.csv", newline="") as fh:
        table = {row["key"]: row["value"] for row in csv.DictReader(fh)}
    for key, val in scalar_stats(expected).items():
        if key.startswith("retinotopy."):
            continue
        if isinstance(val, bool) or val is None or isinstance(val, str):
            assert table[key] == ("" if val is None else str(val)), key
        else:
            assert float(table[key]) == pytest.approx(val, rel=1e-12), key

    info = json.loads((run / "run.json").read_text())
    prov = doc["provenance"]
    assert (prov["seed"], prov["arch"], prov["run_versions"]) == (info["seed"], info["arch"], info["versions"])
    assert prov["config"]["sheet"]["shape"] == [16, 16]
    assert table["provenance.seed"] == str(info["seed"]) and table["provenance.arch"] == info["arch"]
    assert table["provenance.run_versions.numpy"] == info["versions"]["numpy"]
    for png in ("fig4.png", "statistics.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp")), "atomic writes leave no temporary files"


def test_analyse_default_folder_and_unwrapped_retinotopy(runs):
    """The retina wraps (periodic features): magnification must be read across the seam."""
    assert main(["analyse", str(runs[1])]) == 0
    doc = json.loads((runs[1] / "analysis" / "stats.json").read_text())
    retino = doc["stats"]["retinotopy"]
    (lx, ly), (h, w) = doc["provenance"]["config"]["features"]["extent"], doc["provenance"]["config"]["sheet"]["shape"]
    # visual-field area per cortical pixel, uniform over an ordered sheet; the raw (wrapped)
    # x, y maps would add a seam one retina high, inflating the mean and its spread
    assert retino["magnification_mean"] == pytest.approx(lx * ly / (h * w), rel=0.1)
    assert retino["magnification_cv"] < 0.5
    assert retino["fold_fraction"] < 0.1


def test_compare_prints_every_reference_and_the_differences(runs, capsys):
    assert main(["compare", str(runs[0])]) == 0
    text = capsys.readouterr().out
    for value, note, source in REFERENCES.values():
        assert note in text and source in text
        if value is not None:
            assert f"{value:.3f}" in text
    field, od = maps_from_weights(weights_of(runs[0]))
    rho = analyse_map(field, od)["pinwheels"]["density_per_hypercolumn"]
    assert f"{rho:.3f}" in text and f"{rho - math.pi:+.3f}" in text


def test_compare_several_runs_gives_mean_and_sd(runs, capsys):
    assert main(["compare", *map(str, runs), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert [r["seed"] for r in result["runs"]] == [1, 2]
    rhos = [analyse_map(*maps_from_weights(weights_of(r)))["pinwheels"]["density_per_hypercolumn"] for r in runs]
    rho_row = next(s for s in result["summary"] if s["measure"] == "pinwheel_density_per_hypercolumn")
    assert rho_row["mean"] == pytest.approx(np.mean(rhos))
    assert rho_row["sd"] == pytest.approx(np.std(rhos, ddof=1))
    assert rho_row["difference"] == pytest.approx(np.mean(rhos) - math.pi)
    assert main(["compare", *map(str, runs)]) == 0
    assert f"{np.mean(rhos):.3f} \u00b1 {np.std(rhos, ddof=1):.3f}" in capsys.readouterr().out


def test_bad_inputs_give_clear_errors(tmp_path, capsys):
    def run_cli(*argv: str) -> int:
        args = parse(list(argv))
        return args.func(args)

    with pytest.raises(ConfigError, match="no such folder"):
        run_cli("analyse", str(tmp_path / "missing"))
    (tmp_path / "notarun").mkdir()
    with pytest.raises(ConfigError, match="not a cortexsim run folder"):
        run_cli("compare", str(tmp_path / "notarun"))

    unfinished = tmp_path / "unfinished"
    with pytest.raises(RunInterrupted):
        start_run(tiny_config(3), unfinished, progress=False, stop_after=2000)
    with pytest.raises(ConfigError, match=r"unfinished.*cortexsim resume"):
        run_cli("analyse", str(unfinished))
    # the standalone entry point prints one line and exits 2, as the main `cortexsim` CLI does for CortexsimError
    assert main(["analyse", str(unfinished)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "unfinished" in err and err.count("\n") == 1
    assert issubclass(ConfigError, CortexsimError)
