"""The inverted hierarchy, and where natural images fall on the phase diagram.

Usage::

    python figures/fig5_hierarchy_images.py

Writes to ``figures/output/``:

* ``fig5_hierarchy.png``  ocular dominance z = +-z0 on a 32x32 torus, annealed from random
  weights (sigma_h 6 -> 1): z0 = 3 against an (x, y) extent of 32 (columns inside one
  retinotopic map)
  and z0 = 12 larger than the (x, y) extent 8 (the map splits into sub-maps at
  z = -z0 and z = +z0, each filling (x, y)), with the detected sub-maps;
* ``fig5_images.png``     the anisotropy spread sigma of local features of scikit-image's
  natural images and of a pointillist (isotropic) image, the orientation order
  parameter of maps trained on them, on the q / q* axis of the orientation sweep
  (``runs/fig5_sweeps/orientation``, from fig5_phase_transition.py, when present);
* ``fig5_hierarchy_images.json`` the numbers.
"""

from __future__ import annotations

import json
import math
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
OUTPUT = ROOT / "figures" / "output"
SIGMA_H = 2.0
GAIN = 6.0  # lattice units per unit anisotropy: q_eff = GAIN * sigma


def train(source, seed: int, sigma=(6.0, 1.0), epsilon=(0.3, 0.02), steps=200_000, init="random"):
    import cortexsim

    m = cortexsim.SOM(shape=(32, 32), sigma=sigma, epsilon=epsilon, n_steps=steps, init=init,
                      random_state=seed, arch="cpu")
    m.fit(source)
    return m.weights


def hierarchy_panel() -> dict:
    import matplotlib.pyplot as plt

    from cortexsim.analysis.hierarchy import find_submaps
    from cortexsim.features.cortical import CorticalFeatures

    cases = {"normal: z0 = 3 < (x, y) extent 32": (32.0, 3.0), "inverted: z0 = 12 > (x, y) extent 8": (8.0, 12.0)}
    fig, axes = plt.subplots(2, 3, figsize=(12, 8), constrained_layout=True)
    out = {}
    for i, (title, (extent, z0)) in enumerate(cases.items()):
        w = train(CorticalFeatures(extent=(extent, extent), q=0.001, z=z0, z_mode="binary"), seed=0)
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
    fig.savefig(OUTPUT / "fig5_hierarchy.png", dpi=100)
    plt.close(fig)
    return out


def images_panel() -> dict:
    import matplotlib.pyplot as plt

    from cortexsim.analysis import order_parameters as op
    from cortexsim.features.images import NATURAL_IMAGES, ImageFeatures, pointillist_image

    q_star = math.sqrt(math.e) * SIGMA_H
    sets = {"natural (8 scikit-image images)": list(NATURAL_IMAGES), "pointillist (isotropic dots)": [pointillist_image()]}
    res = {}
    for name, imgs in sets.items():
        src = ImageFeatures(imgs, extent=(32.0, 32.0), gain=GAIN)
        w = train(src, seed=0, sigma=SIGMA_H, epsilon=0.05, steps=100_000, init="retinotopic")
        res[name] = {"sigma": src.sigma, "q_eff": src.q_effective, "q_over_q_star": src.q_effective / q_star,
                     "q_rms": op.columnar_rms(op.columnar_field(w, (2, 3)))}
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    table = ROOT / "runs" / "fig5_sweeps" / "orientation" / "results.csv"
    if table.is_file():
        from cortexsim.sweeps.table import read_table

        rows = [r for r in read_table(table) if r["status"] == "complete"]
        ax.plot([r["features.q"] / q_star for r in rows], [r["q_rms"] for r in rows], "o", ms=3, color="0.6",
                label="sweep: fixed q (fig5_phase_transition)")
    for k, (name, r) in enumerate(res.items()):
        ax.plot(r["q_over_q_star"], r["q_rms"], "*", ms=14, color=f"C{k + 1}",
                label=f"{name}: σ = {r['sigma']:.2f}, q_eff = {r['q_eff']:.2f}")
    ax.axvline(1.0, color="k", ls="--", lw=1, label="theory q* = √e σ_h")
    ax.set_xlabel("q_eff / q*   (q_eff = gain × σ of the image set)")
    ax.set_ylabel("rms of the orientation components")
    ax.set_title(f"Maps trained on local image features (gain {GAIN:g}, σ_h = {SIGMA_H:g}, 32×32)")
    ax.legend(fontsize=8)
    fig.savefig(OUTPUT / "fig5_images.png", dpi=110)
    plt.close(fig)
    return res


def main(argv: list[str] | None = None) -> int:
    import argparse

    import matplotlib

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", choices=("hierarchy", "images"), help="redo one panel (the other is kept from the JSON)")
    args = ap.parse_args(argv)
    matplotlib.use("Agg")
    OUTPUT.mkdir(parents=True, exist_ok=True)
    path = OUTPUT / "fig5_hierarchy_images.json"
    out = json.loads(path.read_text()) if args.only and path.is_file() else {}
    if args.only in (None, "hierarchy"):
        out["hierarchy"] = hierarchy_panel()
    if args.only in (None, "images"):
        out["images"] = images_panel()
    print(json.dumps(out, indent=2))
    (OUTPUT / "fig5_hierarchy_images.json").write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
