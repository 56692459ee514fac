"""--param parsing, grid points and the table round trip (no Ray needed)."""

from __future__ import annotations

import pytest

from pathlib import Path

from cortexsim.errors import ConfigError
from cortexsim.sweeps.cli import main
from cortexsim.sweeps.grid import grid_points, parse_param
from cortexsim.sweeps.table import read_table, write_table


def test_range_is_a_linspace_with_ends_included():
    a = parse_param("features.z=1:2:5")
    assert a.path == "features.z"
    assert a.values == pytest.approx((1.0, 1.25, 1.5, 1.75, 2.0))
    assert parse_param("train.n_steps=1000:3000:3").values == (1000, 2000, 3000)
    assert all(isinstance(v, int) for v in parse_param("train.n_steps=1000:3000:3").values)
    assert parse_param("features.z_mode=binary,uniform").values == ("binary", "uniform")


@pytest.mark.parametrize("spec", ["features.z", "z=1:2:3", "features.z=1:2", "features.z=1:2:0",
                                  "features.z=a:2:3", "features.z=1:2:x", "features.z=1,1", "features.z=1:2:1"])
def test_malformed_param_names_the_option_and_the_allowed_form(spec):
    with pytest.raises(ConfigError) as e:
        parse_param(spec)
    assert e.value.field == "--param" and "PATH=start:stop:n" in str(e.value)


def test_grid_is_the_product_times_seeds_with_unique_keys():
    pts = grid_points([parse_param("features.z=1:3:3"), parse_param("train.sigma=2,3")], [0, 1])
    assert len(pts) == 3 * 2 * 2
    assert len({p.key for p in pts}) == len(pts)
    assert pts[0].key == "features.z=1,train.sigma=2__seed=0"
    assert pts[0].as_overrides() == {"features.z": 1, "train.sigma": 2, "experiment.seed": 0}
    with pytest.raises(ConfigError, match="seeds"):
        grid_points([parse_param("experiment.seed=1,2")], [0])


def test_table_round_trip_keeps_row_order_and_types(tmp_path):
    rows = [{"key": "a", "features.z": 1.5, "seed": 0, "status": "complete", "error": "", "run_dir": "runs/a",
             "z_rms": 0.25}, {"key": "b", "features.z": 2.5, "seed": 0, "status": "failed", "error": "X: y",
                              "run_dir": "runs/b"}]
    p = write_table(tmp_path / "results.csv", rows, ["features.z"])
    back = read_table(p)
    assert [r["key"] for r in back] == ["a", "b"]
    assert back[0]["z_rms"] == 0.25 and back[1]["z_rms"] is None and back[1]["error"] == "X: y"


def test_cli_bad_param_exits_2_with_one_line(capsys, tmp_path):
    preset = str(Path(__file__).resolve().parents[1] / "scenes" / "phase_buckling.toml")
    rc = main(["sweep", preset, "--param", "features.z=1:2", "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: --param:") and len(err.strip().splitlines()) == 1
