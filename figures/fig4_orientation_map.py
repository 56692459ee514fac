"""Fig. 4 of Schulten & Zeller: orientation + ocularity map, iso-orientation lines.

Usage::

    python figures/fig4_orientation_map.py --synthetic [--od noise|wave]   # band-pass noise maps
    python figures/fig4_orientation_map.py --train 1     # train the main preset, seed 1 (reused when done)
    python figures/fig4_orientation_map.py RUN_DIR [--periodic/--no-periodic]

``RUN_DIR`` is a folder written by ``cortexsim run``, holding ``weights.npz``
with ``weights`` of shape (H, W, 5) = (x, y, q cos2phi, q sin2phi, z);
``--train S`` makes one, ``runs/fig4_orientation_map/v1_som_seed<S>``, from the
preset ``v1_orientation_ocularity`` (the map of eq. [7] on a torus, ~30-60 s).
Writes ``<out>/fig4_orientation_map_<map>.png`` (the map), ``..._<map>_stats.png``
(its statistics) and their JSON records (the comparison with biology in
``biology``), where ``<map>`` is the run folder's name or ``synthetic_<od>``,
and prints the comparison.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cortexsim.viz.figure_output import figure_name, figure_parser, save, work_dir

NAME = figure_name(__file__)
PRESET = "v1_orientation_ocularity"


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


def trained_run(seed: int, work: Path) -> Path:
    """The main preset trained with ``seed`` in ``work/v1_som_seed<seed>`` (reused when finished)."""
    from cortexsim.presets import load_preset, with_overrides
    from cortexsim.runner import start_run

    out = work / f"v1_som_seed{seed}"
    if not (out / "weights.npz").is_file():
        if out.exists():
            raise SystemExit(f"{out} holds an unfinished run; resume it (cortexsim resume {out}) or delete it")
        print(f"training {PRESET} seed {seed} -> {out}", flush=True)
        start_run(with_overrides(load_preset(PRESET), **{"experiment.seed": seed}), out, progress=False)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = figure_parser(__file__, __doc__, "--synthetic on a 48x48 sheet")
    parser.add_argument("run_dir", nargs="?", help="run folder with weights.npz")
    parser.add_argument("--synthetic", action="store_true", help="use band-pass noise maps")
    parser.add_argument("--train", type=int, metavar="SEED", help=f"train {PRESET} with this seed and draw it")
    parser.add_argument("--od", choices=("noise", "wave"), default="noise", help="synthetic OD pattern")
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--wavelength", type=float, default=16.0)
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic maps")
    parser.add_argument("--periodic", action=argparse.BooleanOptionalAction, default=True)
    args = parser.parse_args(argv)
    if args.quick:
        args.synthetic, args.size, args.wavelength, args.run_dir, args.train = True, 48, 12.0, None, None

    from cortexsim.analysis import analyse_map, compare_with_biology, map_overlays, maps_from_weights
    from cortexsim.viz import plot_fig4, plot_statistics

    if args.synthetic:
        field, od = synthetic_maps(args.size, args.wavelength, args.seed, args.od)
        name, title = f"synthetic_{args.od}", f"synthetic band-pass map (\u039b = {args.wavelength:g} px)"
        config = {"synthetic": {"size": args.size, "wavelength": args.wavelength, "od": args.od}}
        seed, arch = args.seed, None
    elif args.run_dir or args.train is not None:
        from cortexsim.analysis.cli import load_run, provenance

        run = Path(args.run_dir) if args.run_dir else trained_run(args.train, work_dir(__file__, args.out, False))
        field, od = maps_from_weights(np.load(run / "weights.npz")["weights"])
        name, title = run.name, f"run {run.name}"
        if (run / "run.json").is_file():
            prov = provenance(load_run(run))
            config, seed, arch = {"run": prov}, prov.get("seed"), prov.get("arch")
        else:  # a bare weights.npz: no run record to cite
            config, seed, arch = {"run_dir": str(run)}, None, None
    else:
        parser.error("give a run folder, --train SEED or --synthetic")
    config["periodic"] = args.periodic
    stem = f"{NAME}_{name}"
    stats = analyse_map(field, od, periodic=args.periodic)
    rows = compare_with_biology(stats)
    save(plot_fig4(field, map_overlays(field, periodic=args.periodic), od=od, title=title), stem,
         {"config": config, "seed": seed, "arch": arch, "biology": rows}, args.out, dpi=130)
    save(plot_statistics(stats, title=title), f"{stem}_stats",
         {"part_of": stem, "config": config, "seed": seed, "arch": arch}, args.out)
    for r in rows:
        model = "undefined" if r["model"] is None else f"{r['model']:.3f}"
        print(f"{r['measure']:40s} model {model:>10s}   reference: {r['reference_note']} [{r['source']}]")
    print(f"wrote {args.out / stem}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
