"""``cortexsim analyse`` on GCAL run folders (cortexsim.analysis.gcal_analysis, analysis/cli.py)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from cortexsim.analysis import find_pinwheels
from cortexsim.analysis.cli import main as analysis_main
from cortexsim.analysis.gcal_analysis import analyse_gcal_run, is_gcal_run, stable_from
from cortexsim.analysis.peak_fit_spacing import peak_fit_spacing
from run_folders import write_gcal_folder, write_som_folder

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('gcal_analysis')

#: snapshot iteration -> preference shift against the final map (2.0 rad folds to pi - 2.0)
SHIFTS = {10: 1.0, 20: 2.0, 30: 0.05}
WAVELENGTH = 10.0  # of the synthetic map (run_folders.gcal_map), in units


@pytest.fixture(scope="module")
def gcal_folder(tmp_path_factory):
    run = tmp_path_factory.mktemp("gcal") / "run"
    pref, sel = write_gcal_folder(run, SHIFTS)
    return run, pref, sel


def winding_count(pref: np.ndarray) -> int:
    """Pinwheels counted independently: plaquettes around which 2 phi winds by +-2 pi."""
    a = 2 * pref
    loop = [a[:-1, :-1], a[:-1, 1:], a[1:, 1:], a[1:, :-1], a[:-1, :-1]]
    total = sum(np.angle(np.exp(1j * (q - p))) for p, q in zip(loop, loop[1:]))
    return int(np.sum(np.abs(np.rint(total / (2 * np.pi))) == 1))


def test_stability_index_is_the_folded_shift_and_one_for_the_final_map(gcal_folder):
    run, _, _ = gcal_folder
    r = analyse_gcal_run(run)
    assert [t for t, _ in r["stability"]] == [10, 20, 30, 40]
    for t, si in r["stability"][:-1]:
        d = min(SHIFTS[t], math.pi - SHIFTS[t])  # every unit differs by the same angle
        assert si == pytest.approx(1 - 4 * d / math.pi, abs=1e-5)
    assert r["stability"][-1] == (40, 1.0)  # the final map against itself, computed
    assert r["stable_from"] == 30           # SI(30) = 1 - 0.2/pi > 0.9 and stays there
    assert stable_from([(1, 0.95), (2, 0.5), (3, 0.95), (4, 1.0)]) == 3
    assert stable_from([(1, 0.95), (2, 0.5)]) is None


def test_density_is_count_times_spacing_squared_over_area(gcal_folder):
    run, pref, sel = gcal_folder
    r = analyse_gcal_run(run)
    H, W = pref.shape
    n = winding_count(pref)
    assert r["n_pinwheels"] == n > 10
    assert abs(r["spacing"] / WAVELENGTH - 1) < 0.1                    # the synthesised wavelength
    assert r["rho"] == pytest.approx(n / ((H - 1) * (W - 1) / r["spacing"] ** 2), rel=1e-12)
    assert r["spacing_sheet"] == pytest.approx(r["spacing"] / 40.0)     # v1_density of the folder
    # with Stevens et al.'s Lambda: the same pinwheels over the same area
    assert abs(r["spacing_peak_fit"] / WAVELENGTH - 1) < 0.1
    assert r["spacing_peak_fit"] == pytest.approx(peak_fit_spacing(sel * np.exp(2j * pref)), rel=1e-12)
    assert r["rho_peak_fit"] == pytest.approx(n * r["spacing_peak_fit"] ** 2 / ((H - 1) * (W - 1)), rel=1e-12)
    assert r["selectivity"] == pytest.approx(float(sel.mean()), rel=1e-6)
    assert r["stats"]["od"]["spacing_px"] is None and "ocular dominance" in r["od_note"]
    assert r["provenance"]["model"] == "gcal" and r["provenance"]["config"]["gcal"]["v1_density"] == 40.0
    json.dumps(r)  # JSON-serialisable, as the docstring promises


def test_report_numbers_equal_the_analysis_functions(gcal_folder, tmp_path, capsys):
    run, pref, sel = gcal_folder
    assert is_gcal_run(run)
    out = tmp_path / "report"
    assert analysis_main(["analyse", str(run), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "note: GCAL has one eye" in printed and "rho = " in printed
    for f in ("fig4.png", "statistics.png", "stats.json", "stats.csv"):
        assert (out / f).stat().st_size > 0
    r = analyse_gcal_run(run)
    saved = json.loads((out / "stats.json").read_text())
    for key in ("rho", "spacing", "rho_peak_fit", "spacing_peak_fit", "selectivity", "n_pinwheels", "stable_from"):
        assert saved["gcal"][key] == r[key]
    assert f"rho = {r['rho_peak_fit']:.3f}" in printed
    assert [tuple(p) for p in saved["gcal"]["stability"]] == r["stability"]
    assert saved["stats"]["pinwheels"]["count"] == len(find_pinwheels(sel * np.exp(2j * pref), periodic=False))
    assert saved["stats"]["pinwheels"]["density_per_hypercolumn"] == r["rho"]
    assert saved["stats"]["crossing_angles"]["mean_deg"] is None and saved["notes"]
    rows = dict(csv.reader((out / "stats.csv").read_text().splitlines()))
    assert float(rows["gcal.rho"]) == pytest.approx(r["rho"], rel=1e-12)
    assert float(rows["gcal.rho_peak_fit"]) == pytest.approx(r["rho_peak_fit"], rel=1e-12)
    assert float(rows["gcal.stability.20"]) == pytest.approx(r["stability"][1][1], rel=1e-12)
    assert rows["provenance.model"] == "gcal"
    # and `cortexsim compare` reads the same map
    assert analysis_main(["compare", str(run), "--json"]) == 0
    cmp = json.loads(capsys.readouterr().out)
    rho_row = next(x for x in cmp["runs"][0]["rows"] if x["measure"] == "pinwheel_density_per_hypercolumn")
    assert rho_row["model"] == pytest.approx(r["rho"], rel=1e-12)


def test_unfinished_and_foreign_folders_are_one_clear_line(gcal_folder, tmp_path, capsys):
    import shutil

    run, _, _ = gcal_folder
    cut = tmp_path / "cut"
    shutil.copytree(run, cut)
    (cut / "orientation_map.npz").unlink()
    assert analysis_main(["analyse", str(cut)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unfinished" in err and "cortexsim resume" in err
    som = tmp_path / "som"
    write_som_folder(som, [100])
    assert not is_gcal_run(som)
    with pytest.raises(Exception, match="not a GCAL run"):
        analyse_gcal_run(som)


@pytest.mark.slow
def test_a_real_tiny_gcal_run_is_analysed_and_filmed(cpu, tmp_path, capsys):
    """The runner's own GCAL folder (the tiny preset of test_gcal_run.py), end to end."""
    from cortexsim.formation import main as animate_main
    from cortexsim.io import load_npz
    from cortexsim.presets import load_preset, validate_preset
    from cortexsim.runner import start_run
    from run_folders import SCENES

    cfg = load_preset(SCENES / "gcal.toml")
    cfg["gcal"].update(area=1.0, v1_density=10.0, lgn_density=12.0, retina_density=12.0)
    cfg["train"]["n_steps"] = 16
    cfg["output"].update(checkpoint_every=8, snapshot_every=8, metrics_every=16)
    run = start_run(validate_preset(cfg), tmp_path / "run", progress=False)
    r = analyse_gcal_run(run)
    final, _ = load_npz(run / "orientation_map.npz")
    snap, _ = load_npz(run / "snapshots" / "weights_000000008.npz")
    from cortexsim.gcal_run import stability_indices

    assert r["stability"][:-1] == stability_indices(run) and r["stability"][-1] == (16, 1.0)
    assert r["stability"][0][1] == pytest.approx(
        1 - 4 / (np.pi * snap["preference"].size)
        * np.minimum(np.abs(snap["preference"] - final["preference"]) % np.pi,
                     np.pi - np.abs(snap["preference"] - final["preference"]) % np.pi).sum(), abs=1e-9)
    assert r["selectivity"] == pytest.approx(float(final["selectivity"].mean()))
    info = json.loads((run / "run.json").read_text())
    assert r["n_pinwheels"] == info["map"].get("n_pinwheels", r["n_pinwheels"])
    assert analysis_main(["analyse", str(run)]) == 0 and (run / "analysis" / "stats.json").is_file()
    assert animate_main(["animate", str(run), "--quiet"]) == 0
    assert json.loads((run / "formation.gif.json").read_text())["steps"] == [8, 16]
