"""The inverted hierarchy, and where natural images fall on the phase diagram.

Usage::

    python figures/fig5_hierarchy_images.py [--only hierarchy|images] [--quick] [--out DIR]

Writes to ``--out`` (default ``figures/output/``), each picture with its JSON record:

* ``fig5_hierarchy_images_hierarchy.png``  ocular dominance z = +-z0 on a 32x32 torus, annealed from random
  weights (sigma_h 6 -> 1): z0 = 3 against an (x, y) extent of 32 (columns inside one
  retinotopic map)
  and z0 = 12 larger than the (x, y) extent 8 (the map splits into sub-maps at
  z = -z0 and z = +z0, each filling (x, y)), with the detected sub-maps;
* ``fig5_hierarchy_images_images.png``  the anisotropy spread sigma of local features of
  scikit-image's natural images and of a pointillist (isotropic) image, the orientation
  order parameter of maps trained on them, on the q / q* axis of the orientation sweep
  of ``fig5_phase_transition.py`` (drawn when that sweep is there: :func:`orientation_sweep`).
"""

from __future__ import annotations

import math
from pathlib import Path

from cortexsim.viz.figure_output import figure_name, figure_parser, save, work_dir

NAME = figure_name(__file__)
SIGMA_H = 2.0
GAIN = 6.0  # lattice units per unit anisotropy: q_eff = GAIN * sigma
STEPS = {"hierarchy": 200_000, "images": 100_000}
QUICK_STEPS = {"hierarchy": 4_000, "images": 2_000}


def orientation_sweep(out: Path, quick: bool) -> list[dict]:
    """The finished points of ``fig5_phase_transition.py``'s orientation sweep (its work folder,
    ``runs/fig5_phase_transition/orientation``), or [] while that sweep has not been run."""
    from cortexsim.sweeps.table import read_table

    table = work_dir(Path(__file__).with_name("fig5_phase_transition.py"), out, quick) / "orientation" / "results.csv"
    if not table.is_file():
        return []
    return [r for r in read_table(table) if r["status"] == "complete"]


def train(source, seed: int, sigma=(6.0, 1.0), epsilon=(0.3, 0.02), steps=200_000, init="random"):
    import cortexsim

    m = cortexsim.SOM(shape=(32, 32), sigma=sigma, epsilon=epsilon, n_steps=steps, init=init,
                      random_state=seed, arch="cpu")
    m.fit(source)
    return m.weights_


def hierarchy_panel(steps: int):
    """The normal and the inverted hierarchy: the figure and its numbers."""
    import matplotlib.pyplot as plt

    from cortexsim.analysis.hierarchy import find_submaps
    from cortexsim.features.cortical import CorticalFeatures

    cases = {"normal: z0 = 3 < (x, y) extent 32": (32.0, 3.0), "inverted: z0 = 12 > (x, y) extent 8": (8.0, 12.0)}
    fig, axes = plt.subplots(2, 3, figsize=(12, 8), constrained_layout=True)
    out = {}
    for i, (title, (extent, z0)) in enumerate(cases.items()):
        w = train(CorticalFeatures(extent=(extent, extent), q=0.001, z=z0, z_mode="binary"), seed=0, steps=steps)
        sm = find_submaps(w, (extent, extent), component=4)
        out[title] = {"extent": extent, "z0": z0, "count": sm.count, "levels": sm.levels.tolist(),
                      "sizes": sm.size.tolist(), "coverage": sm.coverage.tolist(),
                      "inradius": sm.inradius.tolist()}
        ax = axes[i, 0]
        ax.imshow(w[..., 4], cmap="coolwarm")
        for n in range(len(sm.size)):
            ax.contour(sm.labels == n, levels=[0.5], colors="k", linewidths=0.8)
        ax.set_title(f"{title}\nz; {sm.count} sub-maps fill (x, y)", fontsize=9)
        for j, (comp, name) in enumerate(((0, "x"), (1, "y")), start=1):
            axes[i, j].imshow(w[..., comp], cmap="twilight")
            axes[i, j].set_title(f"{name} (periodic, extent {extent:g})", fontsize=9)
        for a in axes[i]:
            a.set_xticks([])
            a.set_yticks([])
    fig.suptitle("Inverted hierarchy: with the z spread beyond the (x, y) extent the map splits into "
                 "sub-maps r → (x, y, z_n)")
    return fig, out


def images_panel(steps: int, sweep: list[dict]):
    """Image features on the phase diagram: the figure and its numbers."""
    import matplotlib.pyplot as plt

    from cortexsim.analysis import order_parameters as op
    from cortexsim.features.images import NATURAL_IMAGES, ImageFeatures, pointillist_image

    q_star = math.sqrt(math.e) * SIGMA_H
    sets = {"natural (8 scikit-image images)": list(NATURAL_IMAGES), "pointillist (isotropic dots)": [pointillist_image()]}
    res = {}
    for name, imgs in sets.items():
        src = ImageFeatures(imgs, extent=(32.0, 32.0), gain=GAIN)
        w = train(src, seed=0, sigma=SIGMA_H, epsilon=0.05, steps=steps, init="retinotopic")
        res[name] = {"sigma": src.sigma, "q_eff": src.q_effective, "q_over_q_star": src.q_effective / q_star,
                     "q_rms": op.columnar_rms(op.columnar_field(w, (2, 3)))}
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    if sweep:
        ax.plot([r["features.q"] / q_star for r in sweep], [r["q_rms"] for r in sweep], "o", ms=3, color="0.6",
                label="sweep: fixed q (fig5_phase_transition)")
    for k, (name, r) in enumerate(res.items()):
        ax.plot(r["q_over_q_star"], r["q_rms"], "*", ms=14, color=f"C{k + 1}",
                label=f"{name}: σ = {r['sigma']:.2f}, q_eff = {r['q_eff']:.2f}")
    ax.axvline(1.0, color="k", ls="--", lw=1, label="theory q* = √e σ_h")
    ax.set_xlabel("q_eff / q*   (q_eff = gain × σ of the image set)")
    ax.set_ylabel("rms of the orientation components")
    ax.set_title(f"Maps trained on local image features (gain {GAIN:g}, σ_h = {SIGMA_H:g}, 32×32)")
    ax.legend(fontsize=8)
    return fig, res


def main(argv: list[str] | None = None) -> int:
    import json

    ap = figure_parser(__file__, __doc__, f"SOM steps {QUICK_STEPS}")
    ap.add_argument("--only", choices=("hierarchy", "images"), help="redo one panel")
    args = ap.parse_args(argv)
    steps = QUICK_STEPS if args.quick else STEPS
    config = {"sheet": [32, 32], "sigma_h_images": SIGMA_H, "gain": GAIN, "steps": steps}
    if args.only in (None, "hierarchy"):
        fig, out = hierarchy_panel(steps["hierarchy"])
        save(fig, f"{NAME}_hierarchy", {"config": config, "seed": 0, "hierarchy": out}, args.out, dpi=100)
        print(json.dumps(out, indent=2))
    if args.only in (None, "images"):
        sweep = orientation_sweep(args.out, args.quick)
        fig, res = images_panel(steps["images"], sweep)
        save(fig, f"{NAME}_images", {"config": config, "seed": 0, "sweep_points": len(sweep), "images": res},
             args.out)
        print(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
