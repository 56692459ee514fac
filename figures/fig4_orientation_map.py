"""Fig. 4 of Schulten & Zeller: orientation + ocularity map, iso-orientation lines.

Usage::

    python figures/fig4_orientation_map.py --synthetic          # band-pass noise maps
    python figures/fig4_orientation_map.py RUN_DIR [--periodic/--no-periodic]

``RUN_DIR`` is a folder written by ``cortexsim run``, holding ``weights.npz``
with ``weights`` of shape (H, W, 5) = (x, y, q cos2phi, q sin2phi, z).
Writes ``figures/output/fig4_<name>.png`` (map) and
``figures/output/fig4_<name>_stats.png`` (statistics), and prints the
comparison with biology.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

OUTPUT = Path(__file__).resolve().parent / "output"


def synthetic_maps(size: int, wavelength: float, seed: int, od_kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Band-pass complex noise for orientation; OD a plane wave or band-pass real noise."""
    from cortexsim.analysis.synthetic import bandpass_field, bandpass_od, plane_wave_od

    field = bandpass_field((size, size), wavelength, seed=seed)
    # macaque OD / OR wavelength ratio ~ 6/5 (Obermayer & Blasdel 1993)
    od_lambda = 1.2 * wavelength
    if od_kind == "wave":
        od = plane_wave_od((size, size), 0, max(1, round(size / od_lambda)))
    else:
        od = bandpass_od((size, size), od_lambda, seed=seed + 1000)
    return field, od


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run_dir", nargs="?", help="run folder with weights.npz")
    parser.add_argument("--synthetic", action="store_true", help="use band-pass noise maps")
    parser.add_argument("--od", choices=("noise", "wave"), default="noise", help="synthetic OD pattern")
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--wavelength", type=float, default=16.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--periodic", action=argparse.BooleanOptionalAction, default=True)
    args = parser.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    from cortexsim.analysis import analyse_map, compare_with_biology, maps_from_weights
    from cortexsim.viz import plot_fig4, plot_statistics

    if args.synthetic:
        field, od = synthetic_maps(args.size, args.wavelength, args.seed, args.od)
        name, title = f"synthetic_{args.od}", f"synthetic band-pass map (\u039b = {args.wavelength:g} px)"
    elif args.run_dir:
        run = Path(args.run_dir)
        field, od = maps_from_weights(np.load(run / "weights.npz")["weights"])
        name, title = run.name, f"run {run.name}"
    else:
        parser.error("give a run folder or --synthetic")
    OUTPUT.mkdir(parents=True, exist_ok=True)
    fig = plot_fig4(field, None, od, periodic=args.periodic, title=title)
    fig.savefig(OUTPUT / f"fig4_{name}.png", dpi=130)
    stats = analyse_map(field, od, periodic=args.periodic)
    plot_statistics(stats, title=title).savefig(OUTPUT / f"fig4_{name}_stats.png", dpi=110)
    rows = compare_with_biology(stats)
    (OUTPUT / f"fig4_{name}_biology.json").write_text(json.dumps(rows, indent=1))
    for r in rows:
        model = "undefined" if r["model"] is None else f"{r['model']:.3f}"
        print(f"{r['measure']:40s} model {model:>10s}   reference: {r['reference_note']} [{r['source']}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
