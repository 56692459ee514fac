"""``cortexsim analyse`` and ``cortexsim compare``: map statistics of run folders.

    cortexsim analyse RUN_DIR [--out DIR]     # figures + stats.json / stats.csv
    cortexsim compare RUN_DIR... [--json]     # measures beside published references

``analyse`` writes, into ``DIR`` (default ``RUN_DIR/analysis``):

    fig4.png        Fig. 4-style map: orientation (colour), OD borders, pinwheels;
                    iso-orientation lines every 11.25 deg
    statistics.png  crossing-angle histogram, power spectrum, pinwheel-OD distances
    stats.json      {"provenance": ..., "stats": analyse_map(...), "biology": [...]}
    stats.csv       key,value rows: provenance.* then every scalar statistic

A GCAL run folder (``experiment.model = "gcal"``) gets the same four files from its
map measured with sine gratings (:mod:`cortexsim.analysis.gcal_analysis`): fig4.png
without OD borders, statistics.png with the stability index over the snapshots, the
power spectrum and the selectivity histogram, and a ``gcal`` table (rho, Lambda,
selectivity, pinwheels, stability) in stats.json / stats.csv; the OD measures are
undefined, with a note saying why.

Every file is written atomically and records where it came from (run folder,
name, model, seed, arch, step, versions, the run's config).  The `cortexsim` command
adds both subcommands through :func:`register`; :func:`main` runs them alone.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from cortexsim.analysis.biology import compare_with_biology
from cortexsim.analysis.fields import maps_from_weights, retinotopy_from_weights
from cortexsim.analysis.stats import analyse_map, scalar_stats
from cortexsim.errors import ConfigError, run_subcommands


@dataclass(frozen=True)
class RunData:
    """What the analyses need from a finished run folder."""

    path: Path
    weights: np.ndarray            # (H, W, 5) = (x, y, q cos2phi, q sin2phi, z)
    config: dict[str, Any]         # the config the run was made with (from weights.npz meta)
    info: dict[str, Any]           # run.json

    @property
    def periodic(self) -> bool:
        """Maps live on a torus when the sheet does."""
        return self.config.get("sheet", {}).get("topology", "torus") == "torus"

    @property
    def label(self) -> str:
        exp = self.config.get("experiment", {})
        return f"{self.path.name} ({exp.get('model', '?')}, seed {self.info.get('seed', exp.get('seed', '?'))})"


def load_run(run_dir: str | Path) -> RunData:
    """Read a finished run folder; refuse anything else with a message saying why."""
    from cortexsim.io import load_npz

    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError(str(path), "no such folder; give a run folder written by 'cortexsim run'")
    run_json = path / "run.json"
    if not run_json.is_file():
        raise ConfigError(str(path), "is not a cortexsim run folder (no run.json); "
                                     "make one with: cortexsim run PRESET --out DIR")
    try:
        info = json.loads(run_json.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(run_json), f"is not valid JSON ({exc})") from None
    if not isinstance(info, dict):
        raise ConfigError(str(run_json), "is not a run's record (not a JSON object)")
    weights_file = path / "weights.npz"
    if not weights_file.is_file():
        status, step, total = info.get("status", "unknown"), info.get("step", "?"), info.get("n_steps", "?")
        raise ConfigError(str(path), f"run is unfinished (status {status}, step {step} of {total}; "
                                     f"no weights.npz yet); finish it with: cortexsim resume {path}")
    try:
        arrays, meta = load_npz(weights_file)
    except (OSError, ValueError) as exc:
        raise ConfigError(str(weights_file), f"cannot be read ({exc})") from None
    if "weights" not in arrays:
        raise ConfigError(str(weights_file), "has no array 'weights'")
    w = arrays["weights"]
    if w.dtype.kind not in "fiu" or w.ndim != 3 or w.shape[2] != 5 or min(w.shape[:2]) < 2 \
            or not np.isfinite(w).all():
        raise ConfigError(str(weights_file), f"'weights' must be a finite (H, W, 5) cortical map, got shape {w.shape}")
    config = meta.get("config") or _config_from_toml(path)
    return RunData(path=path, weights=arrays["weights"], config=config, info=info)


def _config_from_toml(path: Path) -> dict[str, Any]:
    """Fallback for weights saved without meta: the run's config.toml, if any."""
    import tomllib

    toml = path / "config.toml"
    return tomllib.loads(toml.read_text()) if toml.is_file() else {}


def unwrapped_retinotopy(weights: np.ndarray, config: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Receptive-field position maps (x, y) made continuous across the retina's wrap.

    With periodic features x and y are stored modulo the retina's extent, so
    the map jumps by one extent where it crosses 0; the Jacobian-based
    regularity measures would read that seam as a fold.  Column 0 is unwrapped
    down the rows first, then every row along the columns from it, so the
    result is one continuous map (valid while neighbouring units differ by
    less than half the extent, i.e. for any ordered map).
    """
    x, y = retinotopy_from_weights(weights)
    feats = config.get("features", {})
    if not feats.get("periodic", False) or not feats.get("extent"):
        return x, y
    out = []
    for arr, period in zip((x, y), feats["extent"]):
        a = arr.copy()
        a[:, 0] = np.unwrap(a[:, 0], period=period)
        out.append(np.unwrap(a, period=period, axis=1))
    return out[0], out[1]


def run_statistics(run: RunData) -> dict:
    """:func:`analyse_map` of a run's weights (orientation, OD and retinotopy)."""
    field, od = maps_from_weights(run.weights)
    return analyse_map(field, od, periodic=run.periodic, retinotopy=unwrapped_retinotopy(run.weights, run.config))


def provenance(run: RunData) -> dict[str, Any]:
    """Where a table or figure came from: the run and the software that analysed it."""
    from cortexsim.io import versions

    exp = run.config.get("experiment", {})
    return {"run_dir": str(run.path.resolve()), "name": run.info.get("name", exp.get("name")),
            "model": exp.get("model"), "seed": run.info.get("seed", exp.get("seed")),
            "arch": run.info.get("arch", exp.get("arch")), "step": run.info.get("step"),
            "status": run.info.get("status"), "run_versions": run.info.get("versions"),
            "analysis_versions": versions(), "config": run.config}


# ---------------------------------------------------------------- analyse

def _flat_provenance(prov: dict[str, Any], prefix: str = "provenance.") -> dict[str, Any]:
    """Provenance as dotted key -> scalar; lists (shape, schedules) as JSON text."""
    out: dict[str, Any] = {}
    for key, val in prov.items():
        if isinstance(val, dict):
            out.update(_flat_provenance(val, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = json.dumps(val) if isinstance(val, list) else val
    return out


def stats_csv(prov: dict[str, Any], stats: dict) -> str:
    """``key,value`` rows: provenance first, then every scalar of ``stats``."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["key", "value"])
    for key, val in {**_flat_provenance(prov), **scalar_stats(stats)}.items():
        w.writerow([key, "" if val is None else val])
    return buf.getvalue()


def _png_bytes(fig, description: str) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, metadata={"Description": description})
    plt.close(fig)
    return buf.getvalue()


def gcal_csv_rows(result: dict[str, Any]) -> dict[str, Any]:
    """The ``gcal.*`` rows of stats.csv: the measures and SI per iteration."""
    rows = {f"gcal.{k}": result[k] for k in ("rho", "spacing", "spacing_sheet", "rho_peak_fit", "spacing_peak_fit",
                                             "selectivity", "n_pinwheels", "stable_from", "iteration")}
    rows.update({f"gcal.stability.{it}": si for it, si in result["stability"]})
    return rows


def analyse_gcal_folder(run_dir: str | Path, out_dir: str | Path | None = None) -> tuple[Path, dict[str, Any]]:
    """``cortexsim analyse`` of a GCAL run folder: the four files of :func:`analyse_run`
    from :func:`~cortexsim.analysis.gcal_analysis.analyse_gcal_run`; returns (folder, its result)."""
    from cortexsim.analysis.gcal_analysis import analyse_gcal_run, load_gcal_maps
    from cortexsim.analysis.overlays import map_overlays
    from cortexsim.io import atomic_write_bytes, atomic_write_json, atomic_write_text
    from cortexsim.viz import plot_fig4, plot_gcal_statistics

    path = Path(run_dir)
    out = Path(out_dir) if out_dir is not None else path / "analysis"
    result = analyse_gcal_run(path)
    _, final = load_gcal_maps(path)
    prov, stats = result["provenance"], result["stats"]
    H, W = final.preference.shape
    rho = "undefined" if result["rho"] is None else f"{result['rho']:.2f}"
    title = (f"{prov['name']}: GCAL, central {H}x{W} of V1, seed {prov['seed']}, iteration {result['iteration']}; "
             f"\u03c1 = {rho} ({result['n_pinwheels']} pinwheels)")
    desc = (f"cortexsim {prov['analysis_versions'].get('cortexsim')} analyse {prov['run_dir']} "
            f"seed={prov['seed']} arch={prov['arch']} model=gcal")
    overlays = map_overlays(final.field, periodic=False)
    atomic_write_bytes(out / "fig4.png", _png_bytes(plot_fig4(final.field, overlays, title=title), desc))
    fig = plot_gcal_statistics(stats, result["stability"], final.selectivity, note=result["od_note"], title=title)
    atomic_write_bytes(out / "statistics.png", _png_bytes(fig, desc))
    gcal = {k: v for k, v in result.items() if k not in ("stats", "provenance")}
    atomic_write_json(out / "stats.json", {"provenance": prov, "gcal": gcal, "stats": stats,
                                           "biology": compare_with_biology(stats), "notes": [result["od_note"]]})
    csv_text = stats_csv(prov, stats)
    extra = io.StringIO()
    csv.writer(extra, lineterminator="\n").writerows([k, "" if v is None else v]
                                                      for k, v in gcal_csv_rows(result).items())
    atomic_write_text(out / "stats.csv", csv_text + extra.getvalue())
    return out, result


def analyse_run(run_dir: str | Path, out_dir: str | Path | None = None) -> Path:
    """Write figures and the statistics table of one run; return the output folder."""
    from cortexsim.io import atomic_write_bytes, atomic_write_json, atomic_write_text
    from cortexsim.analysis.gcal_analysis import is_gcal_run
    from cortexsim.analysis.overlays import map_overlays
    from cortexsim.viz import plot_fig4, plot_statistics

    if is_gcal_run(run_dir):
        return analyse_gcal_folder(run_dir, out_dir)[0]
    run = load_run(run_dir)
    out = Path(out_dir) if out_dir is not None else run.path / "analysis"
    stats = run_statistics(run)
    prov = provenance(run)
    rows = compare_with_biology(stats)
    field, od = maps_from_weights(run.weights)
    title = (f"{prov['name']}: {prov['model']} {run.weights.shape[0]}x{run.weights.shape[1]}, "
             f"seed {prov['seed']}, step {prov['step']}")
    desc = (f"cortexsim {prov['analysis_versions'].get('cortexsim')} analyse {prov['run_dir']} "
            f"seed={prov['seed']} arch={prov['arch']} model={prov['model']}")
    overlays = map_overlays(field, periodic=run.periodic)
    atomic_write_bytes(out / "fig4.png", _png_bytes(plot_fig4(field, overlays, od=od, title=title), desc))
    atomic_write_bytes(out / "statistics.png", _png_bytes(plot_statistics(stats, title=title), desc))
    atomic_write_json(out / "stats.json", {"provenance": prov, "stats": stats, "biology": rows})
    atomic_write_text(out / "stats.csv", stats_csv(prov, stats))
    return out


def cmd_analyse(args: argparse.Namespace) -> int:
    from cortexsim.validation import check_output_folder

    from cortexsim.analysis.gcal_analysis import is_gcal_run

    if args.out is not None:
        check_output_folder(args.out)
    if is_gcal_run(args.run_dir):
        out, r = analyse_gcal_folder(args.run_dir, args.out)
        fmt = lambda v, spec: "undefined" if v is None else format(v, spec)  # noqa: E731
        last_si = r["stability"][-2][1] if len(r["stability"]) > 1 else None
        print(f"GCAL, iteration {r['iteration']}: rho = {fmt(r['rho'], '.3f')} ({r['n_pinwheels']} pinwheels), "
              f"Lambda = {fmt(r['spacing'], '.2f')} units (with Stevens et al.'s fitted-peak Lambda "
              f"{fmt(r['spacing_peak_fit'], '.2f')}: rho = {fmt(r['rho_peak_fit'], '.3f')}), "
              f"selectivity {r['selectivity']:.3f}, "
              f"SI of the last snapshot {fmt(last_si, '.3f')}, stable (SI > 0.9) "
              + ("at no snapshot" if r["stable_from"] is None else f"from iteration {r['stable_from']:,}"))
        print(f"note: {r['od_note']}")
    else:
        out = analyse_run(args.run_dir, args.out)
    print(f"wrote {out / 'fig4.png'}, {out / 'statistics.png'}, {out / 'stats.json'}, {out / 'stats.csv'}")
    return 0


# ---------------------------------------------------------------- compare

def _mean_sd(values: list[float | None]) -> dict[str, Any]:
    """Mean and sample sd (ddof=1) of the defined values; sd None for fewer than two."""
    vals = [v for v in values if v is not None and math.isfinite(v)]
    if not vals:
        return {"mean": None, "sd": None, "n": 0}
    return {"mean": float(np.mean(vals)), "sd": float(np.std(vals, ddof=1)) if len(vals) > 1 else None,
            "n": len(vals)}


def comparison(run_dirs: Sequence[str | Path]) -> dict[str, Any]:
    """Per-run biology rows and, per measure, the mean +- sd over runs vs the reference."""
    from cortexsim.analysis.gcal_analysis import analyse_gcal_run, is_gcal_run

    runs = []
    for d in run_dirs:
        if is_gcal_run(d):  # its map is the one measured with gratings, not read from weights
            result = analyse_gcal_run(d)
            prov, stats = result["provenance"], result["stats"]
            label = f"{Path(d).name} (gcal, seed {prov['seed']})"
        else:
            run = load_run(d)
            prov, stats, label = provenance(run), run_statistics(run), run.label
        runs.append({"run_dir": prov["run_dir"], "label": label, "model": prov["model"],
                     "seed": prov["seed"], "arch": prov["arch"], "step": prov["step"],
                     "rows": compare_with_biology(stats)})
    summary = []
    for i, first in enumerate(runs[0]["rows"]):
        ms = _mean_sd([r["rows"][i]["model"] for r in runs])
        ref = first["reference"]
        summary.append({"measure": first["measure"], **ms, "reference": ref,
                        "reference_note": first["reference_note"], "source": first["source"],
                        "difference": None if (ms["mean"] is None or ref is None) else ms["mean"] - ref})
    return {"runs": runs, "summary": summary}


#: short table labels of the measures of :func:`compare_with_biology` (others print their key)
MEASURE_LABELS: dict[str, str] = {
    "pinwheel_density_per_hypercolumn": "pinwheel density \u03c1 (per \u039b\u00b2)",
    "od_or_wavelength_ratio": "\u039b_OD / \u039b_OR",
    "linear_zone_fraction": "linear-zone fraction",
    "crossing_angle_mean_deg": "crossing angle, mean (deg)",
    "crossing_angle_fraction_above_60deg": "crossing angles > 60 deg",
    "pinwheel_od_distance_ratio_to_chance": "pinwheel-OD-border distance / chance",
}

#: above this many runs the table shows only their mean +- sd, not each run
MAX_RUN_COLUMNS = 4


def _fmt(v: float | None, signed: bool = False) -> str:
    if v is None:
        return "-"
    return f"{v:+.3f}" if signed else f"{v:.3f}"


def print_comparison(result: dict[str, Any], console=None) -> None:
    """A rich table: measure, each run's value, mean +- sd (several runs), reference, difference.

    References are footnoted below the table, unwrapped, so each can be read
    (and searched for) whole.
    """
    from rich.console import Console
    from rich.table import Table

    # a pipe or file gets no terminal width; rich would then squeeze the table into 80 columns
    console = console or Console(width=None if sys.stdout.isatty() else 160)
    runs, summary = result["runs"], result["summary"]
    several = len(runs) > 1
    shown = runs if len(runs) <= MAX_RUN_COLUMNS else []
    table = Table(title="model maps vs published measurements", show_lines=False)
    table.add_column("measure")
    for k, r in enumerate(shown, 1):
        table.add_column(f"run {k}" if several else "model", justify="right")
    if several:
        table.add_column(f"mean \u00b1 sd (n={len(runs)})", justify="right")
    table.add_column("reference", justify="right")
    table.add_column("difference", justify="right")
    table.add_column("ref", justify="center")
    for i, s in enumerate(summary):
        cells = [MEASURE_LABELS.get(s["measure"], s["measure"])] + [_fmt(r["rows"][i]["model"]) for r in shown]
        if several:
            sd = "" if s["sd"] is None else f" \u00b1 {s['sd']:.3f}"
            cells.append("-" if s["mean"] is None else f"{s['mean']:.3f}{sd}")
        cells += [_fmt(s["reference"]), _fmt(s["difference"], signed=True), f"[{i + 1}]"]
        table.add_row(*cells)
    for k, r in enumerate(runs, 1):
        prefix = f"run {k}: " if several else "run: "
        console.print(f"{prefix}{r['run_dir']}  ({r['model']}, seed {r['seed']}, arch {r['arch']}, "
                      f"step {r['step']})", soft_wrap=True, markup=False, highlight=False)
    console.print(table)
    note = "difference = mean - reference" if several else "difference = model - reference"
    console.print(f"{note}; '-' where a measure is undefined or has no numeric reference.",
                  soft_wrap=True, markup=False, highlight=False)
    for i, s in enumerate(summary):
        console.print(f"[{i + 1}] {s['measure']}: {s['reference_note']} ({s['source']})", soft_wrap=True, markup=False,
                      highlight=False)


def cmd_compare(args: argparse.Namespace) -> int:
    result = comparison(args.run_dirs)
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        print_comparison(result)
    return 0


# ---------------------------------------------------------------- wiring

def register(subparsers) -> None:
    """Add ``analyse`` and ``compare`` to the ``cortexsim`` subcommands."""
    a = subparsers.add_parser("analyse", help="map statistics and figures of a run folder")
    a.add_argument("run_dir", help="a run folder written by 'cortexsim run'")
    a.add_argument("--out", help="output folder (default: RUN_DIR/analysis)")
    a.set_defaults(func=cmd_analyse)

    c = subparsers.add_parser("compare", help="compare runs' map statistics with published measurements")
    c.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="one or more run folders")
    c.add_argument("--json", action="store_true", help="print JSON instead of a table")
    c.set_defaults(func=cmd_compare)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``analyse`` / ``compare`` without the main `cortexsim` CLI (same error handling)."""
    return run_subcommands(register, "map analysis of run folders", argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
