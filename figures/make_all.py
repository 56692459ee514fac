"""Regenerate every figure, one script after another.

    python figures/make_all.py                 # every figure, full size, into figures/output
    python figures/make_all.py --quick         # smoke pass: tiny sizes, a temporary --out (removed after)
    python figures/make_all.py --replot        # redraw from kept data where a script can; run the rest
    python figures/make_all.py --only fig3_trn_manifold fig6_softarm

Each figure runs as ``python figures/<name>.py ARGS --out DIR`` (``--quick`` added
for the smoke pass), in :data:`FIGURES`' order: a figure that draws another's
results comes after it.  Prints each run's time and exits non-zero when one failed.
docs/gallery.md lists the figures with their full-size run times.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Run:
    """One call of a figure script: its full-size arguments, and ``--replot``'s (None: none)."""

    name: str
    args: tuple[str, ...] = ()
    replot: tuple[str, ...] | None = None
    quick: bool = True          # part of the smoke pass (once per script is enough)

    @property
    def script(self) -> Path:
        return HERE / f"{self.name}.py"


FIGURES: tuple[Run, ...] = (
    Run("fig2_mouse"),
    Run("fig3_trn_manifold"),
    Run("fig4_orientation_map", ("--synthetic",)),
    Run("fig4_orientation_map", ("--synthetic", "--od", "wave"), quick=False),
    Run("fig4_orientation_map", ("--train", "1"), quick=False),
    Run("fig5_phase_transition"),
    Run("fig5_irreversibility"),
    Run("fig5_slowing_down"),                # its fold-survival table: fig5_irreversibility.json
    Run("fig5_hierarchy_images"),            # draws fig5_phase_transition's orientation sweep
    Run("fig6_softarm"),
    Run("fig7_characteristics"),
    Run("fig_som_vs_elastic_net"),
    Run("fig_model_comparison"),             # SOM, elastic net and GCAL (trains 3 GCAL seeds, ~15 min each)
    Run("fig_som_digits"),                   # the SOM as a general tool, beside MiniSom
    Run("fig_mackey_glass", (), ("--replot",)),
    Run("fig11_long_drift", ("--protocol",), ("--replot",)),
    Run("fig11_positioning_error", (), ("--replot",)),     # panel (c): fig11_long_drift's runs
    Run("fig_kohonen_control", (), ("--replot",)),         # reference: fig11_positioning_error's result
    Run("fig_grasp_demo"),
    Run("fig_grasp_learned"),
    Run("fig_path_planning"),
    Run("fig_tracking"),                     # trains (once) its TRN into runs/fig_tracking/
)


def plan(quick: bool, replot: bool, only: list[str] | None) -> list[tuple[Run, list[str]]]:
    """The calls to make: (run, its arguments before ``--out``)."""
    out = []
    for r in FIGURES:
        if only and r.name not in only:
            continue
        if quick:
            if r.quick:
                out.append((r, ["--quick"]))
        elif replot and r.replot is not None:
            out.append((r, list(r.replot)))
        else:
            out.append((r, list(r.args)))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every script with --quick, into a temporary folder")
    ap.add_argument("--replot", action="store_true", help="redraw from kept data where a script supports it")
    ap.add_argument("--out", type=Path, help="output folder (default: figures/output; --quick: a temporary one)")
    ap.add_argument("--keep", action="store_true", help="--quick: keep the temporary folder")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="only these figures (script names without .py)")
    args = ap.parse_args(argv)
    known = {r.name for r in FIGURES}
    if args.only and set(args.only) - known:
        ap.error(f"unknown figure(s): {', '.join(sorted(set(args.only) - known))}")
    temp = args.quick and args.out is None
    out = Path(tempfile.mkdtemp(prefix="cortexsim-figures-")) if temp else (args.out or HERE / "output")
    env = dict(os.environ, MPLBACKEND=os.environ.get("MPLBACKEND", "Agg"))
    failed, times = [], []
    t_all = time.monotonic()
    try:
        for run, extra in plan(args.quick, args.replot, args.only):
            cmd = [sys.executable, str(run.script), *extra, "--out", str(out)]
            print(f"== {run.name} {' '.join(extra)}", flush=True)
            t0 = time.monotonic()
            rc = subprocess.call(cmd, env=env)
            dt = time.monotonic() - t0
            times.append((f"{run.name} {' '.join(extra)}".strip(), dt, rc))
            if rc != 0:
                failed.append(run.name)
    finally:
        if temp and not args.keep:
            shutil.rmtree(out, ignore_errors=True)
    print("\n".join(f"{'FAILED' if rc else 'ok':6s} {dt:7.1f} s  {what}" for what, dt, rc in times))
    print(f"{len(times)} runs, {time.monotonic() - t_all:.0f} s in all, into {out}"
          + (" (removed)" if temp and not args.keep else ""))
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
