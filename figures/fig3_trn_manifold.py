"""Seed Fig. 3: a topology representing network on a box, a rectangle, a line and a circle.

200 units, neural gas + competitive Hebbian rule, shown initially and after
5,000, 10,000, 15,000, 25,000 and 40,000 steps; prints the mean degree per
part (a tetrahedral foam > a carpet of triangles > chains of degree 2) and
the edge precision/recall against the induced Delaunay graph.

    PYTHONPATH=. python figures/fig3_trn_manifold.py [--seed 0] [--out figures/output]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cortexsim.graph import (edge_precision_recall, graph_topographic_error,
                             induced_delaunay_edges, mean_degree)
from cortexsim.manifolds import HeterogeneousManifold
from cortexsim.models.trn import TopologyRepresentingNetwork

SNAPSHOTS = (0, 5_000, 10_000, 15_000, 25_000, 40_000)


def draw_manifold(ax, man: HeterogeneousManifold) -> None:
    (x0, y0, z0), (x1, y1, z1) = man.BOX
    for a, b in [((x0, y0, z0), (x1, y0, z0)), ((x0, y1, z0), (x1, y1, z0)), ((x0, y0, z1), (x1, y0, z1)),
                 ((x0, y1, z1), (x1, y1, z1)), ((x0, y0, z0), (x0, y1, z0)), ((x1, y0, z0), (x1, y1, z0)),
                 ((x0, y0, z1), (x0, y1, z1)), ((x1, y0, z1), (x1, y1, z1)), ((x0, y0, z0), (x0, y0, z1)),
                 ((x1, y0, z0), (x1, y0, z1)), ((x0, y1, z0), (x0, y1, z1)), ((x1, y1, z0), (x1, y1, z1))]:
        ax.plot(*zip(a, b), color="0.75", lw=0.6)
    (rx0, ry0), (rx1, ry1), rz = man.RECT
    ax.plot([rx0, rx1, rx1, rx0, rx0], [ry0, ry0, ry1, ry1, ry0], [rz] * 5, color="0.75", lw=0.6)
    ax.plot(*zip(*man.LINE), color="0.75", lw=0.6)
    c, r = man.CIRCLE
    phi = np.linspace(0, 2 * np.pi, 100)
    ax.plot(np.full_like(phi, c[0]), c[1] + r * np.cos(phi), c[2] + r * np.sin(phi), color="0.75", lw=0.6)


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "output")
    args = ap.parse_args()

    man = HeterogeneousManifold()
    trn = TopologyRepresentingNetwork(200, n_steps=SNAPSHOTS[-1], random_state=args.seed)
    trn._start(man)  # fit() without the training: the snapshots train in stages
    fig = plt.figure(figsize=(18, 6.5))
    for k, t in enumerate(SNAPSHOTS):
        trn.train_steps(man, t - trn.t_)
        w, e = trn.cluster_centers_, trn.edges_
        ax = fig.add_subplot(2, 3, k + 1, projection="3d")
        draw_manifold(ax, man)
        seg = w[e]
        for s in seg:
            ax.plot(s[:, 0], s[:, 1], s[:, 2], color="k", lw=0.5)
        ax.scatter(w[:, 0], w[:, 1], w[:, 2], s=6, color="tab:red", depthshade=False)
        ax.set_title(f"t = {t:,}  ({len(e)} edges)", fontsize=11, y=0.8)
        ax.set_xlim(0, 6.1)
        ax.set_ylim(-0.05, 1.05)
        ax.set_zlim(-0.05, 1.05)
        ax.set_box_aspect((6.1, 1.1, 1.1), zoom=1.1)
        ax.view_init(elev=30, azim=-58)
        ax.set_axis_off()
        part = man.part_of(w)
        deg = "  ".join(f"{name} {mean_degree(e, 200, np.flatnonzero(part == p)):5.2f} ({(part == p).sum():3d} units)"
                        for p, name in enumerate(man.part_names))
        print(f"t = {t:6,d}  mean degree: {deg}")
    x = man.sample(400_000, np.random.default_rng(12345))
    p, r = edge_precision_recall(e, induced_delaunay_edges(w, x))
    cross = int(np.sum(part[e[:, 0]] != part[e[:, 1]]))
    te = graph_topographic_error(w, e, x[:100_000])
    print(f"against the induced Delaunay graph: precision {p:.3f}, recall {r:.3f}; "
          f"edges between parts {cross}; topographic error {te:.4f}")
    fig.suptitle("Topology representing network (neural gas + competitive Hebbian rule), 200 units", y=0.98)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.95, wspace=0, hspace=0)
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "fig3_trn_manifold.png", dpi=110)
    print(f"wrote {args.out / 'fig3_trn_manifold.png'}")


if __name__ == "__main__":
    main()
