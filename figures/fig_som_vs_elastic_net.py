"""SOM vs elastic net: orientation + ocularity maps and their statistics side by side.

Erwin, Obermayer & Schulten (1995) compared the models of visual-cortex maps,
among them the self-organising feature map and the elastic net, on exactly
these measures.  This figure does the same for cortexsim's two presets.

Usage::

    python figures/fig_som_vs_elastic_net.py                      # train seeds 1-3 of both presets
    python figures/fig_som_vs_elastic_net.py --seeds 1 2 3 4 5 --work /tmp/runs
    python figures/fig_som_vs_elastic_net.py --som RUN... --en RUN...   # use finished runs

Writes ``<out>/fig_som_vs_elastic_net.png`` and its JSON record (per-run and
mean +- sd numbers, with each run's seed, arch and versions).  The trained runs
are kept in ``--work`` (default ``runs/fig_som_vs_elastic_net``) and reused, so
an interrupted call can simply be repeated.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from cortexsim.viz.figure_output import figure_name, figure_parser, save, work_dir

NAME = figure_name(__file__)
PRESETS = {"som": "v1_orientation_ocularity", "elastic_net": "v1_elastic_net"}
QUICK_STEPS = 3_000     # --quick: one seed of each preset, this many steps
TITLES = {"som": "SOM", "elastic_net": "elastic net"}

#: the scalar measures summarised per model: key -> (label, path into analyse_map's dict)
MEASURES: dict[str, tuple[str, tuple[str, ...]]] = {
    "rho": ("pinwheel density \u03c1 (per \u039b\u00b2)", ("pinwheels", "density_per_hypercolumn")),
    "lambda_or_px": ("\u039b_OR (px)", ("orientation_spacing", "spectral_px")),
    "od_or_ratio": ("\u039b_OD / \u039b_OR", ("od", "od_or_wavelength_ratio")),
    "crossing_mean_deg": ("crossing angle, mean (deg)", ("crossing_angles", "mean_deg")),
    "crossing_modal_bin_deg": ("crossing angle, modal bin (deg)", ()),
    "linear_zone_fraction": ("linear-zone fraction", ("zones", "linear_zone_fraction")),
    "pinwheel_od_ratio": ("pinwheel-OD-border distance / chance", ("pinwheel_od_position", "ratio_to_chance")),
}
#: published values drawn next to the model numbers (see cortexsim.analysis.biology)
REFERENCE = {"rho": math.pi, "od_or_ratio": 1.2, "crossing_mean_deg": 90.0, "linear_zone_fraction": 0.5}


def train_runs(model: str, seeds: list[int], work: Path, steps: int | None = None) -> list[Path]:
    """Finished run folders of ``model``'s preset, one per seed (reusing finished ones);
    ``steps`` overrides the preset's training steps."""
    from cortexsim.presets import load_preset, with_overrides
    from cortexsim.runner import start_run

    cfg = load_preset(PRESETS[model])
    if steps is not None:
        cfg = with_overrides(cfg, **{"train.n_steps": steps})
    runs = []
    for seed in seeds:
        out = work / f"{model}_seed{seed}"
        if not (out / "weights.npz").is_file():
            if out.exists():
                raise SystemExit(f"{out} holds an unfinished run; resume it (cortexsim resume {out}) or delete it")
            print(f"training {model} seed {seed} -> {out}", flush=True)
            start_run(with_overrides(cfg, **{"experiment.seed": seed}), out, progress=False)
        runs.append(out)
    return runs


def _get(stats: dict, path: tuple[str, ...]) -> float | None:
    node: Any = stats
    for key in path:
        node = (node or {}).get(key)
    return None if node is None else float(node)


def modal_bin(stats: dict) -> float | None:
    """Lower edge (deg) of the most populated 10-deg bin of the crossing-angle histogram."""
    ca = stats.get("crossing_angles") or {}
    if not ca.get("fraction"):
        return None
    return float(ca["bins_deg"][int(np.argmax(ca["fraction"]))])


def summarise(run_dirs: list[Path]) -> dict[str, Any]:
    """Per-run measures and their mean +- sd; the mean crossing-angle histogram."""
    from cortexsim.analysis.cli import load_run, provenance, run_statistics

    per_run, hists = [], []
    for d in run_dirs:
        run = load_run(d)
        stats = run_statistics(run)
        prov = provenance(run)
        values = {k: (modal_bin(stats) if k == "crossing_modal_bin_deg" else _get(stats, path))
                  for k, (_, path) in MEASURES.items()}
        per_run.append({"run_dir": prov["run_dir"], "seed": prov["seed"], "arch": prov["arch"],
                        "step": prov["step"], "elapsed_s": run.info.get("elapsed_s"),
                        "versions": prov["run_versions"], "values": values})
        hists.append(stats["crossing_angles"]["fraction"])
        bins = stats["crossing_angles"]["bins_deg"]
    summary = {}
    for k in MEASURES:
        vals = [r["values"][k] for r in per_run if r["values"][k] is not None]
        summary[k] = {"mean": float(np.mean(vals)) if vals else None,
                      "sd": float(np.std(vals, ddof=1)) if len(vals) > 1 else None, "n": len(vals)}
    mean_hist = np.mean(hists, axis=0)
    return {"runs": per_run, "summary": summary, "crossing_bins_deg": bins,
            "crossing_fraction_mean": mean_hist.tolist(),
            "crossing_modal_bin_of_mean_deg": float(bins[int(np.argmax(mean_hist))]),
            "config": load_run(run_dirs[0]).config}


def _fmt(s: dict) -> str:
    if s["mean"] is None:
        return "-"
    return f"{s['mean']:.2f}" + ("" if s["sd"] is None else f" \u00b1 {s['sd']:.2f}")


def draw(results: dict[str, dict], first_runs: dict[str, Path]):
    """Maps of each model's first run (top: colour, bottom: iso-orientation lines) and the statistics."""
    import matplotlib.pyplot as plt

    from cortexsim.analysis import map_overlays, maps_from_weights
    from cortexsim.analysis.cli import load_run
    from cortexsim.viz import colour_circle, plot_iso_orientation, plot_orientation_ocularity

    models = list(results)
    fig = plt.figure(figsize=(16, 10))
    grid = fig.add_gridspec(2, 3, width_ratios=[1, 1, 1.25], wspace=0.12, hspace=0.14,
                            left=0.03, right=0.98, top=0.9, bottom=0.04)
    for col, model in enumerate(models):
        run = load_run(first_runs[model])
        field, od = maps_from_weights(run.weights)
        overlays = map_overlays(field, periodic=run.periodic)
        seed = results[model]["runs"][0]["seed"]
        top = fig.add_subplot(grid[0, col])
        plot_orientation_ocularity(field, None, od, ax=top, pinwheels=overlays.pinwheels,
                                   title=f"{TITLES[model]} {run.weights.shape[0]}x{run.weights.shape[1]}, seed {seed}: "
                                         f"orientation, OD borders")
        bottom = fig.add_subplot(grid[1, col])
        plot_iso_orientation(overlays.iso_lines, field.shape, od, ax=bottom, pinwheels=overlays.pinwheels,
                             title="iso-orientation lines (11.25\N{DEGREE SIGN}), OD borders, pinwheels")
    colour_circle(fig.add_axes((0.0, 0.91, 0.06, 0.08)))

    hist_ax = fig.add_subplot(grid[0, 2])
    width = 10.0 / (len(models) + 1)
    for k, model in enumerate(models):
        r = results[model]
        edges = np.asarray(r["crossing_bins_deg"])
        hist_ax.bar(edges[:-1] + (k + 0.5) * width, r["crossing_fraction_mean"], width=width, align="edge",
                    color=("tab:blue", "tab:orange")[k % 2], edgecolor="k", lw=0.5,
                    label=f"{TITLES[model]} (n={len(r['runs'])})")
    hist_ax.axhline(1 / 9, ls="--", color="k", lw=0.8, label="chance (uniform)")
    hist_ax.set_xlabel("angle between iso-orientation line and OD border (deg)", fontsize=8)
    hist_ax.set_ylabel("fraction of border points", fontsize=8)
    hist_ax.set_title("crossing angles (mean histogram over seeds)", fontsize=9)
    hist_ax.legend(fontsize=7)
    hist_ax.tick_params(labelsize=7)

    table_ax = fig.add_subplot(grid[1, 2])
    table_ax.axis("off")
    rows = [[label] + [_fmt(results[m]["summary"][k]) for m in models]
            + [f"{REFERENCE[k]:.2f}" if k in REFERENCE else "-"] for k, (label, _) in MEASURES.items()]
    rows.append(["run time per seed (s)"] + [f"{np.mean([x['elapsed_s'] for x in results[m]['runs']]):.0f}"
                                             for m in models] + ["-"])
    tab = table_ax.table(cellText=rows, colLabels=["mean \u00b1 sd over seeds"]
                         + [TITLES[m] for m in models] + ["biology"], loc="center", cellLoc="center",
                         colWidths=[0.5] + [0.19] * len(models) + [0.12])
    tab.auto_set_font_size(False)
    tab.set_fontsize(8)
    tab.scale(1.0, 1.7)
    table_ax.set_title("map statistics (biology: Kaschube 2010; Obermayer & Blasdel 1993)", fontsize=9)
    fig.suptitle("SOM vs elastic net on v = (x, y, q cos2\u03c6, q sin2\u03c6, z)  "
                 "(cf. Erwin, Obermayer & Schulten 1995)", fontsize=11)
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = figure_parser(__file__, __doc__, f"seed 1 of each preset, {QUICK_STEPS:,} steps")
    parser.add_argument("--som", nargs="+", help="finished SOM run folders (else trained)")
    parser.add_argument("--en", nargs="+", help="finished elastic-net run folders (else trained)")
    parser.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3], help="seeds to train (default 1 2 3)")
    parser.add_argument("--work", type=Path, help="folder for trained runs (default: runs/fig_som_vs_elastic_net)")
    args = parser.parse_args(argv)
    steps = QUICK_STEPS if args.quick else None
    if args.quick:
        args.seeds = [1]

    from cortexsim.io import versions

    work = args.work or work_dir(__file__, args.out, args.quick)
    runs = {"som": [Path(p) for p in args.som] if args.som else train_runs("som", args.seeds, work, steps),
            "elastic_net": [Path(p) for p in args.en] if args.en else train_runs("elastic_net", args.seeds, work, steps)}
    results = {m: summarise(r) for m, r in runs.items()}
    fig = draw(results, {m: r[0] for m, r in runs.items()})
    seeds = {m: [x["seed"] for x in r["runs"]] for m, r in results.items()}
    save(fig, NAME, {"config": {"presets": PRESETS, "steps": steps or "the presets'"}, "seed": seeds,
                     "arch": sorted({x["arch"] for r in results.values() for x in r["runs"]}),
                     "measures": {k: label for k, (label, _) in MEASURES.items()}, "reference": REFERENCE,
                     "analysis_versions": versions(), "models": results}, args.out)
    for m, r in results.items():
        print(f"{TITLES[m]:>20}: " + ", ".join(f"{k} {_fmt(s)}" for k, s in r["summary"].items()))
    print(f"wrote {args.out / NAME}.png and .json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
