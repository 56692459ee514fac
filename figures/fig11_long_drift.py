"""Fig. 11 (long drift): does continued learning keep the TRN controller's error down?

The experiment (maps, arms, drift conditions, continued-learning modes) is
:mod:`cortexsim.robot.experiments.drift`; its runs are kept in
``<out>/fig11_long_drift_runs.json`` (:mod:`cortexsim.robot.experiments.drift_store`),
so conditions, modes and seeds may be simulated separately, by several processes
at once, and drawn together.  Pictures (block means of 20 movements, mean over
seeds, band = min..max over seeds):

* ``fig11_long_drift.png``: the runs with 3 corrections per movement, per drift
  condition: error after the coarse move, after the corrections, and the difference
  to the frozen map on the same arm and targets;
* ``fig11_long_drift_full.png`` / ``fig11_long_drift_reachable.png``: the runs with
  the full Fig. 11 controller (``--corrections preset``: up to 10 corrections,
  adaptive gain, backtracking), targets drawn on the fresh arm / with the drifting
  arm's current gains: error, fraction <= 1 px, corrective steps used;
* ``fig11_long_drift.json``: the summaries per run and their means (``table``), the
  README's headline (``headline``) and the winner statistics.

Usage::

    python figures/fig11_long_drift.py --protocol      # every published run the store lacks, then draw
    python figures/fig11_long_drift.py --replot        # draw from the store
    python figures/fig11_long_drift.py --condition slow --moves 480 --corrections preset \\
        --targets reachable --seeds 0 1 2 3 4 --modes frozen "learning theta only + shared offset"
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from cortexsim.robot.experiments import drift
from cortexsim.robot.experiments.drift_store import DEFAULT_MOVES, DriftStore, RunKey, open_store
from cortexsim.viz.figure_output import figure_name, figure_parser, save, work_dir

NAME = figure_name(__file__)
COLORS = {"frozen": "tab:gray", "learning (final rates)": "tab:blue",
          "learning (rates >= 0.3)": "tab:orange", "learning (final rates) + shared offset": "tab:purple",
          "learning theta only + shared offset": "tab:green"}
QUICK = {"moves": 8, "block": 4, "train_steps": 30}


def blocks(values: list[float], block: int) -> np.ndarray:
    a = np.array(values, float)
    n = len(a) // block
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # a block of NaN only: NaN
        return np.array([np.nanmean(a[i * block:(i + 1) * block]) for i in range(n)])


def _length(seeds: dict[int, Any]) -> int:
    return len(next(iter(seeds.values()))["final_px"])


def plot(store: DriftStore, block: int):
    """The runs with 3 corrections: one column per drift condition."""
    import matplotlib.pyplot as plt

    nc = str(drift.DRIFT_CORRECTIONS)
    runs = {k: store.runs(k) for k in store.keys() if k.corrections == nc}
    conds = [k for c in drift.CONDITIONS if c != "none" for k in runs if k.condition == c]
    if not conds:
        raise SystemExit(f"{store.path}: no runs with {nc} corrections to plot; simulate first")
    reference = [v["frozen"] for k, v in runs.items() if k.condition == "none" and "frozen" in v]
    reference = max(reference, key=_length) if reference else None
    fig, axes = plt.subplots(3, len(conds), figsize=(6.5 * len(conds), 11), squeeze=False, sharey="row")
    for j, key in enumerate(conds):
        frozen = runs[key].get("frozen", {})
        for mname, seeds in runs[key].items():
            color = COLORS.get(mname, "k")
            for i, what in enumerate(("coarse_px", "final_px")):
                y = np.array([blocks(r[what], block) for r in seeds.values()])
                x = (np.arange(y.shape[1]) + 1) * block
                ax = axes[i, j]
                ax.plot(x, y.mean(axis=0), "-o", ms=3, color=color, label=f"{mname} ({len(seeds)} seeds)")
                if len(seeds) > 1:
                    ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=color, alpha=0.12, lw=0)
            if mname != "frozen" and frozen:
                # Paired with the frozen map (same arm seed, same targets, same drift realisation).
                common = [s for s in seeds if s in frozen]
                d = np.array([blocks(seeds[s]["final_px"], block) - blocks(frozen[s]["final_px"], block)
                              for s in common])
                x = (np.arange(d.shape[1]) + 1) * block
                axes[2, j].plot(x, d.mean(axis=0), "-o", ms=3, color=color, label=mname)
                if len(common) > 1:
                    axes[2, j].fill_between(x, d.min(axis=0), d.max(axis=0), color=color, alpha=0.12, lw=0)
        if reference is not None:
            n = _length(next(iter(runs[key].values())))     # this column's length
            for i, what in enumerate(("coarse_px", "final_px")):
                y = np.array([blocks(r[what][:n], block) for r in reference.values()])
                x = (np.arange(y.shape[1]) + 1) * block
                axes[i, j].plot(x, y.mean(axis=0), "k--", lw=1, label=f"frozen, no drift ({len(reference)} seeds)")
        axes[2, j].axhline(0.0, color="k", lw=0.8)
        axes[2, j].set_title(f"after {nc} corrections, minus the frozen map's (paired per seed)", fontsize=9)
        axes[2, j].set_xlabel(f"movements under drift (block means of {block})")
        axes[2, j].set_ylabel("difference (px); < 0: learning better")
        axes[2, j].grid(True, alpha=0.3)
        shown = runs[key].get("frozen") or next(iter(runs[key].values()))
        minutes = np.mean([r["time_s"][-1] for r in shown.values()]) / 60
        axes[0, j].set_title(f"{drift.describe(key.condition)}\ncoarse move", fontsize=9)
        axes[1, j].set_title(f"after {nc} corrections", fontsize=9)
        for i in range(2):
            ax = axes[i, j]
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xlabel(f"movements under drift (block means of {block}; {minutes:.0f} simulated min in all)")
            ax.axhline(1.0, color="k", lw=0.8, ls=":")
        axes[0, j].set_ylabel("error after the coarse move (px)")
        axes[1, j].set_ylabel(f"error after {nc} corrections (px)")
    axes[0, 0].legend(fontsize=7)
    axes[2, 0].legend(fontsize=7)
    fig.suptitle("TRN controller under long drift: frozen map vs continued learning "
                 "(mean over seeds, band min..max)", fontsize=10)
    fig.tight_layout()
    return fig, conds


def plot_full(store: DriftStore, targets: str, block: int):
    """The runs with another corrections setting (``preset``: the full controller), these targets.

    One column per condition (and corrections setting); rows: the error after the
    coarse move and at the end of each movement, the fraction of movements ending
    <= 1 px, the corrective steps used and the steps to first reach 1 px.  The
    no-drift reference (``none``, frozen, same corrections setting; without drift
    both kinds of targets coincide) is dashed.
    """
    import matplotlib.pyplot as plt

    nc = str(drift.DRIFT_CORRECTIONS)
    runs = {k: store.runs(k) for k in store.keys() if k.corrections != nc}
    conds = [k for c in drift.CONDITIONS if c != "none" for k in runs if k.condition == c and k.targets == targets]
    if not conds:
        conds = [k for k in runs if k.targets == targets]      # only the reference so far
    rows = (("coarse_px", "error after the coarse move (px):\nthe map itself"),
            ("final_px", "error at the end of the movement (px)"),
            ("le_1px", "fraction of movements ending <= 1 px"),
            ("n_corr", "corrective steps used (eq. [3])"),
            ("to_1px", "corrective steps to first reach <= 1 px\n(movements and seeds that did)"))
    fig, axes = plt.subplots(len(rows), len(conds), figsize=(max(6.5 * len(conds), 8), 16), squeeze=False,
                             sharey="row")
    for j, key in enumerate(conds):
        refs = [v["frozen"] for k, v in runs.items() if k.condition == "none" and k.corrections == key.corrections
                and "frozen" in v and k != key]
        ref = max(refs, key=_length) if refs else None
        curves = [(m, seeds, COLORS.get(m, "k"), "-o", f"{m} ({len(seeds)} seeds)") for m, seeds in runs[key].items()]
        if ref is not None:
            curves.append(("reference", ref, "k", "--x", f"frozen, no drift ({len(ref)} seeds)"))
        n = _length(next(iter(runs[key].values())))
        for mname, seeds, color, style, label in curves:
            for i, (what, _) in enumerate(rows):
                if what == "le_1px":
                    vals = [[float(v <= 1.0) if np.isfinite(v) else 0.0 for v in r["final_px"][:n]]
                            for r in seeds.values()]
                elif what == "to_1px":
                    if any(what not in r for r in seeds.values()):
                        continue
                    vals = [[v if v >= 0 else np.nan for v in r[what][:n]] for r in seeds.values()]
                else:
                    vals = [r[what][:n] for r in seeds.values()]
                y = np.array([blocks(v, block) for v in vals])
                x = (np.arange(y.shape[1]) + 1) * block
                ax = axes[i, j]
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)     # to_1px: blocks no seed reached
                    mean, lo, hi = np.nanmean(y, axis=0), np.nanmin(y, axis=0), np.nanmax(y, axis=0)
                ax.plot(x, mean, style, ms=3, lw=1.5 if style == "-o" else 1, color=color, label=label)
                if len(seeds) > 1:
                    ax.fill_between(x, lo, hi, color=color, alpha=0.12 if style == "-o" else 0.07, lw=0)
        shown = runs[key].get("frozen") or next(iter(runs[key].values()))
        minutes = np.mean([r["time_s"][-1] for r in shown.values()]) / 60
        what = drift.describe(key.condition)
        if key.targets == "reachable":
            what += ";\ntargets drawn with the arm's current gains (reachable now)"
        cc = next(iter(shown.values())).get("corrections", {})
        axes[0, j].set_title(f"{what}; {key.moves} movements, {minutes:.0f} simulated min\n"
                             f"{drift.corrections_label(key.corrections)}: at most {cc.get('n_corrections', '?')}, "
                             f"stop at {cc.get('tolerance_px', '?')} px", fontsize=9)
        axes[0, j].set_yscale("log")
        axes[1, j].set_yscale("log")
        axes[1, j].axhline(1.0, color="k", lw=0.8, ls=":")
        axes[2, j].set_ylim(-0.02, 1.02)
        if cc.get("n_corrections"):
            axes[3, j].axhline(cc["n_corrections"], color="k", lw=0.8, ls=":")
            axes[3, j].set_ylim(0, cc["n_corrections"] + 0.5)
            axes[4, j].set_ylim(0, cc["n_corrections"] + 0.5)
        axes[0, j].legend(fontsize=7)
        for i, (_, ylabel) in enumerate(rows):
            axes[i, j].grid(True, which="both", alpha=0.3)
            axes[i, j].set_ylabel(ylabel)
        axes[-1, j].set_xlabel(f"movements under drift (block means of {block})")
    fig.suptitle("TRN controller with the full Fig. 11 feedback under long drift:\nfrozen map vs continued "
                 "learning (mean over seeds, band min..max)", fontsize=10)
    fig.tight_layout()
    return fig, conds


def headline(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The README's numbers: second-half means of the headline run, per mode and seed, and the
    no-drift reference of the same maps."""
    out: dict[str, Any] = {"key": vars(drift.HEADLINE), "reference_key": vars(drift.REFERENCE)}
    for mode in ("frozen", "learning theta only + shared offset"):
        r = drift.find(rows, drift.HEADLINE, mode)
        if r is not None:
            out[mode] = {k: {"mean": r["mean"][k], "per_seed": {s: v[k] for s, v in r["per_seed"].items()}}
                         for k in ("coarse_first_half", "coarse_second_half", "final_second_half",
                                   "le_1px_second_half")}
    ref = drift.find(rows, drift.REFERENCE, "frozen")
    if ref is not None:
        out["no_drift_final_second_half"] = {"mean": ref["mean"]["final_second_half"],
                                             "per_seed": {s: v["final_second_half"] for s, v in ref["per_seed"].items()}}
    return out


def draw(store: DriftStore, out: Path, block: int) -> None:
    rows = drift.table(store, block)
    seeds = sorted({int(r["seed"]) for r in store.records})
    cfg = {**drift.config(), "block": block, "store": store.path.name}
    fig, conds = plot(store, block)
    save(fig, NAME, {"config": cfg, "seed": {"maps": seeds, "arm": "30000 + seed", "targets": "[seed, 40]"},
                     "drawn": [vars(k) for k in conds], "headline": headline(rows), "table": rows,
                     "winners": store.winners}, out)
    print(f"wrote {out / NAME}.png")
    keys = [k for k in store.keys() if k.corrections != str(drift.DRIFT_CORRECTIONS)]
    for targets, part in (("nominal", "full"), ("reachable", "reachable")):
        if any(k.targets == targets for k in keys):
            fig, conds = plot_full(store, targets, block)
            save(fig, f"{NAME}_{part}", {"part_of": NAME, "config": cfg, "seed": {"maps": seeds},
                                        "drawn": [vars(k) for k in conds]}, out)
            print(f"wrote {out / NAME}_{part}.png")


def corrections_arg(value: str) -> str:
    """``--corrections``: a number of corrections, or ``preset`` (the map's own setting)."""
    if value == "preset":
        return value
    try:
        n = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer or 'preset', got {value!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError("--corrections must be >= 0")
    return str(n)


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, f"1 seed, maps of {QUICK['train_steps']} steps, {QUICK['moves']} "
                                          "movements, 2 modes, 3 and the preset's corrections")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--condition", nargs="+", choices=list(drift.CONDITIONS), default=list(drift.CONDITIONS))
    ap.add_argument("--modes", nargs="+", choices=list(drift.MODES), default=list(drift.MODES))
    ap.add_argument("--moves", type=int, default=DEFAULT_MOVES,
                    help="goal-directed movements under drift per run")
    ap.add_argument("--corrections", type=corrections_arg, default=str(drift.DRIFT_CORRECTIONS), metavar="N|preset",
                    help=f"corrections of eq. [3] per movement (default {drift.DRIFT_CORRECTIONS}); 'preset': the "
                         "controller preset's own n_corrections (the full Fig. 11 controller)")
    ap.add_argument("--targets", choices=("nominal", "reachable"), default="nominal",
                    help="nominal: targets drawn on the fresh arm (default); reachable: each drawn, when "
                         "shown, on an arm with the drifting arm's current gains")
    ap.add_argument("--maps", type=Path, help="folder of map_s<seed>/controller.npz (default: runs/fig11_long_drift)")
    ap.add_argument("--replot", action="store_true", help="draw from the store without simulating")
    ap.add_argument("--protocol", action="store_true",
                    help="simulate every published run the store lacks (drift.PROTOCOL), then draw")
    ap.add_argument("--fresh", action="store_true", help="empty the store before simulating")
    args = ap.parse_args(argv)
    maps = args.maps or work_dir(__file__, args.out, args.quick)
    store = open_store(args.out)
    block = QUICK["block"] if args.quick else drift.BLOCK
    if args.quick:
        for key, modes in ((RunKey("slow", QUICK["moves"]), ("frozen", "learning theta only + shared offset")),
                           (RunKey("slow", QUICK["moves"], "preset", "reachable"), ("frozen",))):
            drift.run_experiment(store, [key], modes, [0], maps, train_steps=QUICK["train_steps"], block=block)
    elif args.protocol:
        drift.run_protocol(store, maps)
    elif not args.replot:
        if args.moves < block:
            raise SystemExit(f"--moves must be >= {block}")
        if args.fresh:
            store.clear()
        keys = [RunKey(c, args.moves, args.corrections, args.targets) for c in args.condition]
        drift.run_experiment(store, keys, args.modes, args.seeds, maps)
    draw(store, args.out, block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
