"""SOM, elastic net and GCAL on one table of map measures, beside the animals' maps.

Erwin, Obermayer & Schulten (1995) compared the models proposed for the visual
cortex's maps on the same measures; Schulten & Zeller point to that comparison.
This figure makes it for cortexsim's three: the self-organising feature map
(preset ``v1_orientation_ocularity``), the elastic net (``v1_elastic_net``) and
GCAL (Stevens, Law, Antolík & Bednar 2013; ``scenes/gcal.toml``), several seeds each:

* rho = n_pinwheels Lambda^2 / A (Kaschube et al. 2010), Lambda the spectral column
  spacing of :func:`cortexsim.analysis.analyse_map` (the same estimator for all three), and
  beside it with Lambda as Stevens et al. (2013) measure it for GCAL, the fitted peak of the
  ring-mean spectrum (:mod:`cortexsim.analysis.peak_fit_spacing`), again for all three;
* selectivity, measured as experimentalists do, with sine gratings (vector average over
  8 orientations x 16 phases, :mod:`cortexsim.analysis.gratings`): GCAL's own run
  measurement (of V1's afferent response, as Stevens et al. measure their maps), the SOM's and elastic net's through :func:`~cortexsim.analysis.gratings.feature_responder`
  (the median angle between that preference and the one read from the weights is recorded too);
* stability, Stevens et al.'s SI = 1 - (4 / (n pi)) sum_i |F_i - O_i| (orientation differences
  folded into [0, pi/2]) of every snapshot's map against the final map: the SI of the last
  snapshot and the first iteration from which SI stays above 0.9, and the SI curves over the
  run beside Stevens et al.'s published GCAL curve (their Fig. 9F);
* for the two models with ocular dominance, Lambda_OD / Lambda_OR, the iso-orientation /
  OD-border crossing angles and the pinwheel-OD distance; linear zones for all three
  (the measures of ``figures/fig_som_vs_elastic_net.py``, whose functions this reuses).

Usage::

    python figures/fig_model_comparison.py                     # train seeds 1-3 of each (GCAL: ~15 min a seed)
    python figures/fig_model_comparison.py --som RUN... --en RUN... --gcal-runs RUN...   # finished runs

Writes ``<out>/fig_model_comparison.png`` and its JSON record (per-run and mean +- sd
numbers, each run's seed, arch, iterations and versions).  Trained runs are kept in
``--work`` (default ``runs/fig_model_comparison``) and reused.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
# the SOM-vs-elastic-net figure's measures and runs (a script in this folder, on the path when run)
from fig_som_vs_elastic_net import MEASURES as OD_MEASURES
from fig_som_vs_elastic_net import summarise, train_runs

from cortexsim.analysis.biology import STEVENS_2013_GCAL_SI
from cortexsim.viz.figure_output import figure_name, figure_parser, save, work_dir

NAME = figure_name(__file__)
TITLES = {"som": "SOM", "elastic_net": "elastic net", "gcal": "GCAL"}
COLOURS = {"som": "tab:blue", "elastic_net": "tab:orange", "gcal": "tab:green"}
GCAL_PRESET = "gcal"
QUICK_STEPS = 3_000        # --quick: SOM and elastic net steps (one seed each)
QUICK_GCAL = {"train.n_steps": 200, "gcal.area": 1.0, "gcal.v1_density": 24.0, "output.snapshot_every": 100,
              "output.checkpoint_every": 100, "output.metrics_every": 100}
#: the SOM's and elastic net's grating protocol (feature_responder): a receptive field of this many
#: lattice units in (x, y) and in feature space, gratings of 4 cycles across the sheet
GRATING_WIDTH = 2.5
GRATING_CYCLES = 4.0
N_ORIENTATIONS, N_PHASES = 8, 16
STABLE_SI = 0.9

#: table rows: key -> label (values per run in "values"; None where the model does not define it)
ROWS: dict[str, str] = {
    "rho": "pinwheel density \u03c1 (per \u039b\u00b2)",
    "rho_peak_fit": "\u03c1, \u039b as Stevens et al. (fitted peak)",
    "lambda_or_px": "\u039b_OR (lattice units)",
    "selectivity": "grating selectivity (GCAL: afferent)",
    "si_last_snapshot": "SI, last snapshot vs final",
    "stable_from_fraction": "SI stays > 0.9 from (fraction of run)",
    "od_or_ratio": "\u039b_OD / \u039b_OR",
    "crossing_mean_deg": "crossing angle, mean (deg)",
    "linear_zone_fraction": "linear-zone fraction",
    "pinwheel_od_ratio": "pinwheel-OD-border distance / chance",
}
#: macaque references (Obermayer & Blasdel 1993) per row, and Stevens et al.'s GCAL at 19,000 iterations
REFERENCE = {"rho": math.pi, "rho_peak_fit": math.pi, "od_or_ratio": 1.2, "crossing_mean_deg": 90.0, "linear_zone_fraction": 0.5,
             "si_last_snapshot": STEVENS_2013_GCAL_SI[19_000]}


def gcal_train_runs(seeds: list[int], work: Path, overrides: dict[str, Any] | None = None) -> list[Path]:
    """Finished GCAL run folders of the CPU preset, one per seed (reusing finished ones)."""
    from cortexsim.presets import load_preset, with_overrides
    from cortexsim.runner import start_run

    cfg = with_overrides(load_preset(GCAL_PRESET), **(overrides or {}))
    runs = []
    for seed in seeds:
        out = work / f"gcal_seed{seed}"
        if not (out / "orientation_map.npz").is_file():
            if out.exists():
                raise SystemExit(f"{out} holds an unfinished run; resume it (cortexsim resume {out}) or delete it")
            print(f"training GCAL seed {seed} -> {out}", flush=True)
            start_run(with_overrides(cfg, **{"experiment.seed": seed}), out, progress=False)
        runs.append(out)
    return runs


def preference_of(weights: np.ndarray) -> np.ndarray:
    """Orientation preference arg(w3 + i w4) / 2 in [0, pi) of (H, W, 5) cortical prototypes."""
    return (np.angle(weights[..., 2] + 1j * weights[..., 3]) % (2 * np.pi)) / 2


def grating_measurement(weights: np.ndarray, config: dict[str, Any]):
    """The SOM's or elastic net's sheet measured with sine gratings (8 x 16, vector average)."""
    from cortexsim.analysis.gratings import feature_responder, measure_orientation

    f = config["features"]
    extent = [float(e) for e in f["extent"]]
    respond = feature_responder(weights, extent, q=float(f["q"]), width=GRATING_WIDTH,
                                frequency=GRATING_CYCLES / extent[0], z=0.0, periodic=bool(f["periodic"]))
    return measure_orientation(respond, N_ORIENTATIONS, N_PHASES)


def stability_curve(run_dir: Path, final_pref: np.ndarray) -> list[tuple[int, float]]:
    """(step, SI) of every weight snapshot's preference against the final preference."""
    from cortexsim.analysis.gratings import stability_index
    from cortexsim.io import load_npz

    curve = []
    for f in sorted((run_dir / "snapshots").glob("weights_*.npz")):
        arrays, meta = load_npz(f)
        curve.append((int(meta["step"]), stability_index(preference_of(arrays["weights"]), final_pref)))
    return curve


def stable_from(curve: list[tuple[int, float]], final_step: int) -> int | None:
    """First iteration from which SI stays above 0.9 (the final map, SI 1, closes the curve)."""
    from cortexsim.analysis.gcal_analysis import stable_from as first_stable

    return first_stable([*curve, (final_step, 1.0)], STABLE_SI)


def _mean_sd(vals: list[float | None]) -> dict[str, Any]:
    v = [x for x in vals if x is not None]
    return {"mean": float(np.mean(v)) if v else None, "sd": float(np.std(v, ddof=1)) if len(v) > 1 else None,
            "n": len(v)}


def _peak_fit_rho(field: np.ndarray, periodic: bool) -> float | None:
    """rho with Stevens et al.'s Lambda (None where no spectral peak can be fitted)."""
    from cortexsim.analysis.peak_fit_spacing import peak_fit_density
    from cortexsim.errors import ConfigError

    try:
        return peak_fit_density(field, periodic=periodic)
    except ConfigError:
        return None


def feature_model_summary(run_dirs: list[Path]) -> dict[str, Any]:
    """The SOM's or elastic net's measures: fig_som_vs_elastic_net's, gratings and stability."""
    from cortexsim.analysis import maps_from_weights
    from cortexsim.analysis.cli import load_run

    base = summarise(run_dirs)
    for entry, d in zip(base["runs"], run_dirs):
        run = load_run(d)
        final_pref = preference_of(run.weights)
        m = grating_measurement(run.weights, run.config)
        d_ang = np.abs(m.preference - final_pref) % np.pi
        curve = stability_curve(Path(d), final_pref)
        v = entry["values"]
        start = stable_from(curve, entry["step"])
        field, _ = maps_from_weights(run.weights)
        v.update(rho_peak_fit=_peak_fit_rho(field, bool(run.periodic)), selectivity=float(m.selectivity.mean()),
                 si_last_snapshot=curve[-1][1] if curve else None,
                 stable_from_fraction=None if start is None else start / entry["step"])
        entry.update(stability=curve, stable_from=start,
                     grating_vs_weights_median_deg=float(np.degrees(np.median(np.minimum(d_ang, np.pi - d_ang)))))
    base["summary"] = {k: _mean_sd([r["values"].get(k) for r in base["runs"]]) for k in ROWS}
    return base


def gcal_summary(run_dirs: list[Path]) -> dict[str, Any]:
    """GCAL's measures from its run folders (cortexsim.analysis.gcal_analysis)."""
    import json

    from cortexsim.analysis.gcal_analysis import analyse_gcal_run

    runs = []
    for d in run_dirs:
        r = analyse_gcal_run(d)
        stats, prov = r["stats"], r["provenance"]
        curve = [(int(it), float(si)) for it, si in r["stability"]]
        snaps = [c for c in curve if c[0] < r["iteration"]]
        info = json.loads((Path(d) / "run.json").read_text())
        values = {"rho": r["rho"], "rho_peak_fit": r["rho_peak_fit"], "lambda_or_px": stats["orientation_spacing"]["spectral_px"],
                  "selectivity": r["selectivity"], "si_last_snapshot": snaps[-1][1] if snaps else None,
                  "stable_from_fraction": None if r["stable_from"] is None else r["stable_from"] / r["iteration"],
                  "od_or_ratio": None, "crossing_mean_deg": None, "pinwheel_od_ratio": None,
                  "linear_zone_fraction": stats["zones"]["linear_zone_fraction"]}
        runs.append({"run_dir": prov["run_dir"], "seed": prov["seed"], "arch": prov["arch"], "step": r["iteration"],
                     "elapsed_s": info.get("elapsed_s"), "versions": prov["run_versions"], "values": values,
                     "n_pinwheels": r["n_pinwheels"], "stability": curve, "stable_from": r["stable_from"],
                     "measurement": {k: prov["config"].get("gcal", {}).get(k)
                                     for k in ("n_orientations", "n_phases", "grating_frequency", "contrast")}})
    return {"runs": runs, "summary": {k: _mean_sd([r["values"].get(k) for r in runs]) for k in ROWS},
            "note": "one eye: no OD measures"}


def model_label(cfg: dict[str, Any]) -> str:
    """GCAL, or the paper's L model (no gain control, fixed threshold), or a mixture."""
    g = cfg.get("gcal", {})
    gc, ho = bool(g.get("gain_control", True)), bool(g.get("homeostasis", True))
    return "GCAL" if gc and ho else "L" if not (gc or ho) else ("GCL" if gc else "AL")


def metrics_at(run_dir: Path, step: int) -> dict[str, Any] | None:
    """The metrics.csv row of ``step`` (rho and selectivity as the run measured them), or None."""
    import csv

    path = Path(run_dir) / "metrics.csv"
    if not path.is_file():
        return None
    with path.open() as fh:
        for row in csv.DictReader(fh):
            if int(row["step"]) == step:
                return row
    return None


def map_formed(row: dict[str, Any]) -> bool:
    """Whether training made a map: the measured selectivity at least doubled from the initial
    random weights' (an L model that never fires at low contrast keeps its initial map, whose
    random pinwheels still give a rho)."""
    if row["rho"] is None:
        return False
    return row["initial_selectivity"] is None or row["selectivity"] >= 2 * row["initial_selectivity"]


def contrast_sweep(run_dirs: list[Path], gcal_runs: list[Path]) -> dict[str, Any]:
    """rho and selectivity of GCAL and L runs trained at different contrasts (Stevens et al. 2013's
    robustness test), with the 100 % GCAL runs at the sweep's iteration count beside them."""
    from cortexsim.analysis.gcal_analysis import analyse_gcal_run

    rows = []
    for d in run_dirs:
        r = analyse_gcal_run(d)
        cfg = r["provenance"]["config"]
        start, end = metrics_at(Path(d), 0), metrics_at(Path(d), r["iteration"])
        rows.append({"model": model_label(cfg), "contrast": float(cfg["gcal"]["contrast"]), "iterations": r["iteration"],
                     "rho": r["rho"], "selectivity": r["selectivity"], "n_pinwheels": r["n_pinwheels"],
                     "initial_selectivity": None if start is None else float(start["selectivity"]),
                     "final_training_activity": None if end is None else float(end["mean_activity"]),
                     "seed": r["provenance"]["seed"], "run_dir": r["provenance"]["run_dir"], "source": "run"})
        rows[-1]["map_formed"] = map_formed(rows[-1])
    have = {(row["model"], row["contrast"], row["iterations"]) for row in rows}
    for it in sorted({row["iterations"] for row in rows}):
        for d in gcal_runs:
            m = metrics_at(Path(d), it)
            if m is None or ("GCAL", 100.0, it) in have:
                continue
            cfg = analyse_gcal_run(d)["provenance"]["config"]
            start = metrics_at(Path(d), 0)
            rows.append({"model": model_label(cfg), "contrast": float(cfg["gcal"]["contrast"]), "iterations": it,
                         "rho": float(m["rho"]) if m["rho"] else None, "selectivity": float(m["selectivity"]),
                         "n_pinwheels": None, "initial_selectivity": None if start is None else float(start["selectivity"]),
                         "final_training_activity": float(m["mean_activity"]),
                         "seed": cfg["experiment"]["seed"], "run_dir": str(d),
                         "source": f"metrics.csv row at iteration {it} of a full-length run"})
            rows[-1]["map_formed"] = map_formed(rows[-1])
            break  # one seed per point, as the sweep's
    rows.sort(key=lambda x: (x["model"], x["contrast"]))
    return {"rows": rows, "note": "each point one seed; iterations as listed per row (the paper: 20,000)"}


def draw_sweep(ax, sweep: dict[str, Any]) -> None:
    """rho against training contrast for GCAL and the L model; crosses at the bottom: no map (rho undefined)."""
    colours = {"GCAL": COLOURS["gcal"], "L": "tab:red"}
    lines = sorted({(r["model"], r["iterations"]) for r in sweep["rows"]}, key=lambda k: (k[0], -k[1]))
    for n, (model, its) in enumerate(lines):
        pts = [r for r in sweep["rows"] if (r["model"], r["iterations"]) == (model, its)]
        c = [p["contrast"] for p in pts]
        rho = [p["rho"] if p["map_formed"] else np.nan for p in pts]
        style = "o-" if its == max(k[1] for k in lines if k[0] == model) else "s:"
        ax.plot(c, rho, style, color=colours.get(model, "0.4"), label=f"{model}, {its:,} iterations")
        nomap = [p["contrast"] for p in pts if not p["map_formed"]]
        ax.plot(nomap, np.full(len(nomap), 0.3), "x", color=colours.get(model, "0.4"), ms=9, mew=2)
    from cortexsim.analysis.biology import STEVENS_2013_L_RHO_15

    ax.plot([15], [STEVENS_2013_L_RHO_15], "*", color="tab:red", mec="k", ms=13,
            label="L at 15 %, Stevens et al. 2013 Fig. 3B")
    ax.axhline(math.pi, color="k", ls="--", lw=1)
    ax.axhspan(0.9 * math.pi, 1.1 * math.pi, color="k", alpha=0.07)
    ax.set_xscale("log")
    ax.set_xlim(7, 140)
    ax.set_xticks([10, 15, 25, 50, 100], ["10", "15", "25", "50", "100"])
    ax.set_xlabel("training contrast (%)", fontsize=9)
    ax.set_ylabel("\u03c1 (per \u039b\u00b2)", fontsize=9)
    ax.set_ylim(0, max(6.5, ax.get_ylim()[1]))
    ax.set_title("robustness to contrast (one seed per point; x: no map formed,\n"
                 "selectivity not above twice the initial random weights')", fontsize=9)
    ax.legend(fontsize=8)


def draw_stability(ax, results: dict[str, dict]) -> None:
    """SI of every snapshot against the final map over the run (mean +- sd over seeds, thin lines
    the seeds), beside Stevens et al. (2013)'s published GCAL curve (their Fig. 9F)."""
    from cortexsim.analysis.biology import STEVENS_2013_GCAL_SI

    for model, res in results.items():
        curves = [r["stability"] for r in res["runs"] if r.get("stability")]
        if not curves:
            continue
        for r, c in zip(res["runs"], curves):
            ax.plot([it / r["step"] for it, _ in c], [si for _, si in c], color=COLOURS[model], lw=0.5, alpha=0.5)
        n = min(len(c) for c in curves)
        x = np.array([it for it, _ in curves[0][:n]]) / res["runs"][0]["step"]
        y = np.array([[si for _, si in c[:n]] for c in curves])
        ax.plot(x, y.mean(0), color=COLOURS[model], lw=2, label=f"{TITLES[model]} (n={len(curves)})")
        if len(curves) > 1:
            ax.fill_between(x, y.mean(0) - y.std(0, ddof=1), y.mean(0) + y.std(0, ddof=1), color=COLOURS[model],
                            alpha=0.2, lw=0)
    it = np.array(list(STEVENS_2013_GCAL_SI))
    ax.plot(it / 20_000, list(STEVENS_2013_GCAL_SI.values()), "k--", lw=1.5,
            label="GCAL, Stevens et al. 2013 Fig. 9F\n(10 seeds, read off the figure)")
    ax.axhline(STABLE_SI, color="0.5", lw=0.8, ls=":")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("fraction of the run (GCAL: of 20,000 iterations)", fontsize=9)
    ax.set_ylabel("SI against the final map", fontsize=9)
    ax.set_title("stability over development (each snapshot against the final map)", fontsize=9)
    ax.legend(fontsize=8, loc="lower right")


def _fmt(s: dict, digits: int = 2) -> str:
    if s["mean"] is None:
        return "n/a"
    return f"{s['mean']:.{digits}f}" + ("" if s["sd"] is None else f" \u00b1 {s['sd']:.{digits}f}")


def _num(v: float | None) -> str:
    return "undefined" if v is None else f"{v:.2f}"


def _first_map(model: str, run_dir: Path):
    """(complex orientation field, OD map or None, title) of a model's first run."""
    if model == "gcal":
        from cortexsim.analysis.gcal_analysis import load_gcal_maps

        final = load_gcal_maps(run_dir)[1]
        return final.field, None, "measured with gratings"
    from cortexsim.analysis import maps_from_weights
    from cortexsim.analysis.cli import load_run

    field, od = maps_from_weights(load_run(run_dir).weights)
    return field, od, "from weights, OD borders"


def draw(results: dict[str, dict], first_runs: dict[str, Path], sweep: dict[str, Any] | None = None):
    """Top: each model's first map with its pinwheels; bottom: rho per seed against the
    references, rho against training contrast (when ``sweep``), and the table of every
    measure (mean +- sd over seeds)."""
    import matplotlib.pyplot as plt

    from cortexsim.analysis import map_overlays
    from cortexsim.analysis.biology import KASCHUBE_2010_RHO
    from cortexsim.viz import colour_circle, plot_orientation_ocularity

    models = list(results)
    fig = plt.figure(figsize=(23, 12.5))
    outer = fig.add_gridspec(2, 1, height_ratios=[1, 1.0], hspace=0.2, left=0.04, right=0.99, top=0.91, bottom=0.06)
    grid = outer[0].subgridspec(1, 3, wspace=0.16)
    low = outer[1].subgridspec(1, 4, width_ratios=[1, 1, 1, 1.9] if sweep else [1, 1, 0.001, 1.9], wspace=0.25)
    for col, model in enumerate(models):
        field, od, how = _first_map(model, first_runs[model])
        periodic = model != "gcal"
        overlays = map_overlays(field, periodic=periodic)
        r0 = results[model]["runs"][0]
        ax = fig.add_subplot(grid[0, col])
        plot_orientation_ocularity(field, None, od, ax=ax, pinwheels=overlays.pinwheels,
                                   title=f"{TITLES[model]} {field.shape[0]}x{field.shape[1]}, seed {r0['seed']} "
                                         f"({how}); \u03c1 = {_num(r0['values']['rho'])}")
    colour_circle(fig.add_axes((0.0, 0.92, 0.06, 0.07)))

    bar = fig.add_subplot(low[0, 0])
    labels, x = [], 0
    for model in models:
        vals = [r["values"]["rho"] for r in results[model]["runs"] if r["values"]["rho"] is not None]
        labels.append(f"{TITLES[model]}\n(n={len(vals)})")
        x += 1
        if not vals:  # no map yet (e.g. a --quick GCAL): nothing to draw
            continue
        bar.bar(x - 1, np.mean(vals), color=COLOURS[model], alpha=0.6, edgecolor="k", lw=0.5,
                yerr=np.std(vals, ddof=1) if len(vals) > 1 else None, capsize=4)
        bar.plot(np.full(len(vals), x - 1) + np.linspace(-0.15, 0.15, len(vals)), vals, "k.", ms=5)
        fitted = [r["values"].get("rho_peak_fit") for r in results[model]["runs"]]
        fitted = [v for v in fitted if v is not None]
        if fitted:
            bar.plot(np.full(len(fitted), x - 1) + 0.3, fitted, "D", color=COLOURS[model], mec="k", ms=4,
                     label="\u03c1 with Stevens et al.'s \u039b (fitted peak)" if model == models[0] else None)
    for species, (mean, sd) in KASCHUBE_2010_RHO.items():
        bar.bar(x, mean, yerr=sd, color="0.8", edgecolor="k", lw=0.5, capsize=4)
        labels.append(f"{species}\n(Kaschube)")
        x += 1
    bar.axhline(math.pi, color="k", ls="--", lw=1, label="\u03c0")
    bar.axhspan(0.9 * math.pi, 1.1 * math.pi, color="k", alpha=0.07, label="\u03c0 \u00b1 10 %")
    bar.set_xticks(range(x), labels, fontsize=7)
    bar.set_ylabel("pinwheels per \u039b\u00b2", fontsize=9)
    bar.set_ylim(0, max(5.0, bar.get_ylim()[1]))
    bar.set_title("pinwheel density (bars: mean \u00b1 sd over seeds; dots: seeds)", fontsize=9)
    bar.legend(fontsize=8, loc="upper right")

    draw_stability(fig.add_subplot(low[0, 1]), results)
    if sweep:
        draw_sweep(fig.add_subplot(low[0, 2]), sweep)
    table_ax = fig.add_subplot(low[0, 3])
    table_ax.axis("off")
    digits = {"selectivity": 3, "si_last_snapshot": 3}
    rows = [[label] + [_fmt(results[m]["summary"][k], digits.get(k, 2)) for m in models]
            + [f"{REFERENCE[k]:.2f}" if k in REFERENCE else "-"] for k, label in ROWS.items()]
    rows.append(["iterations (steps) per run"] + [f"{results[m]['runs'][0]['step']:,}" for m in models] + ["-"])
    rows.append(["run time per seed (s)"] + [f"{np.mean([r['elapsed_s'] or np.nan for r in results[m]['runs']]):.0f}"
                                             for m in models] + ["-"])
    tab = table_ax.table(cellText=rows, colLabels=["mean \u00b1 sd over seeds"] + [TITLES[m] for m in models]
                         + ["reference"], loc="center", cellLoc="center", colWidths=[0.37, 0.17, 0.17, 0.17, 0.1])
    tab.auto_set_font_size(False)
    tab.set_fontsize(9)
    tab.scale(1.0, 1.75)
    table_ax.set_title("map measures; reference: \u03c1 Kaschube et al. 2010, OD and zones macaque (Obermayer &\n"
                       "Blasdel 1993), SI Stevens et al. 2013's GCAL at 19,000 of 20,000 iterations (Fig. 9F)", fontsize=9)
    fig.suptitle("Models of V1 maps side by side (cf. Erwin, Obermayer & Schulten 1995): SOM, elastic net, "
                 "GCAL (Stevens, Law, Antol\u00edk & Bednar 2013)", fontsize=12)
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = figure_parser(__file__, __doc__, f"seed 1 of each; SOM/elastic net {QUICK_STEPS:,} steps, "
                                              f"GCAL {QUICK_GCAL['train.n_steps']} iterations at density 24")
    parser.add_argument("--som", nargs="+", help="finished SOM run folders (else trained)")
    parser.add_argument("--en", nargs="+", help="finished elastic-net run folders (else trained)")
    parser.add_argument("--gcal-runs", nargs="+", help="finished GCAL run folders (else trained)")
    parser.add_argument("--contrast-runs", nargs="+",
                        help="finished GCAL / L-model runs at other training contrasts (the contrast panel)")
    parser.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3], help="seeds to train (default 1 2 3)")
    parser.add_argument("--work", type=Path, help="folder for trained runs (default: runs/fig_model_comparison)")
    args = parser.parse_args(argv)
    if args.quick:
        args.seeds = [1]
    steps = QUICK_STEPS if args.quick else None

    from cortexsim.analysis.biology import KASCHUBE_2010_RHO
    from cortexsim.io import versions

    work = args.work or work_dir(__file__, args.out, args.quick)
    runs = {"som": [Path(p) for p in args.som] if args.som else train_runs("som", args.seeds, work, steps),
            "elastic_net": [Path(p) for p in args.en] if args.en else train_runs("elastic_net", args.seeds, work, steps),
            "gcal": [Path(p) for p in args.gcal_runs] if args.gcal_runs else
            gcal_train_runs(args.seeds, work, QUICK_GCAL if args.quick else None)}
    results = {m: (gcal_summary(r) if m == "gcal" else feature_model_summary(r)) for m, r in runs.items()}
    sweep = contrast_sweep([Path(p) for p in args.contrast_runs], runs["gcal"]) if args.contrast_runs else None
    fig = draw(results, {m: r[0] for m, r in runs.items()}, sweep)
    seeds = {m: [x["seed"] for x in r["runs"]] for m, r in results.items()}
    save(fig, NAME, {"config": {"presets": {"som": "v1_orientation_ocularity", "elastic_net": "v1_elastic_net",
                                            "gcal": GCAL_PRESET},
                                "quick": bool(args.quick), "som_en_steps": steps or "the presets'",
                                "gcal_overrides": QUICK_GCAL if args.quick else None,
                                "feature_grating": {"width": GRATING_WIDTH, "cycles_per_sheet": GRATING_CYCLES,
                                                    "n_orientations": N_ORIENTATIONS, "n_phases": N_PHASES}},
                     "seed": seeds, "arch": sorted({x["arch"] for r in results.values() for x in r["runs"]}),
                     "rows": ROWS, "reference": REFERENCE,
                     "kaschube_2010_rho": KASCHUBE_2010_RHO,
                     "od_measures_of": {k: lab for k, (lab, _) in OD_MEASURES.items()},
                     "analysis_versions": versions(), "models": results, "contrast_sweep": sweep}, args.out)
    for m, r in results.items():
        print(f"{TITLES[m]:>12}: " + ", ".join(f"{k} {_fmt(s)}" for k, s in r["summary"].items()))
    for row in (sweep or {}).get("rows", []):
        print(f"contrast sweep: {row['model']:>4} {row['contrast']:5.0f} %  {row['iterations']:>6,} it.  "
              f"rho {_num(row['rho'])}  selectivity {row['selectivity']:.3f}  map formed {row['map_formed']}")
    print(f"wrote {args.out / NAME}.png and .json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
