"""Fig. 3 of Schulten & Zeller: a topology representing network on a box, a rectangle, a line and a circle.

200 units learn the manifold by the neural gas (Martinetz & Schulten's rank-ordered
update) and the competitive Hebbian rule (an edge between the two units nearest each
sample), shown initially and after 5,000, 10,000, 15,000, 25,000 and 40,000 steps.
The graph's mean degree follows each part's dimension (a tetrahedral foam in the box >
a carpet of triangles on the rectangle > chains of degree 2 on the line and circle);
its edges are compared with the induced Delaunay graph (precision and recall).

    python figures/fig3_trn_manifold.py [--seed 0] [--quick] [--out DIR]
"""

from __future__ import annotations

import numpy as np

from cortexsim.graph import (edge_precision_recall, graph_topographic_error,
                             induced_delaunay_edges, mean_degree)
from cortexsim.manifolds import HeterogeneousManifold
from cortexsim.models.trn import TopologyRepresentingNetwork
from cortexsim.viz.figure_output import figure_name, figure_parser, save

NAME = figure_name(__file__)
SNAPSHOTS = (0, 5_000, 10_000, 15_000, 25_000, 40_000)
UNITS = 200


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


def train(man: HeterogeneousManifold, seed: int, snapshots: tuple[int, ...], units: int = UNITS) -> list[dict]:
    """The network at each snapshot: step, units, edges and the mean degree per part."""
    trn = TopologyRepresentingNetwork(units, n_steps=snapshots[-1], random_state=seed)
    trn.initialize(man)  # fit() without the training: the snapshots train in stages
    out = []
    for t in snapshots:
        trn.train_steps(man, t - trn.t_)
        w, e = trn.cluster_centers_, trn.edges_
        part = man.part_of(w)
        deg = {name: {"mean_degree": float(mean_degree(e, units, np.flatnonzero(part == p))),
                      "units": int((part == p).sum())} for p, name in enumerate(man.part_names)}
        print(f"t = {t:6,d}  mean degree: " + "  ".join(f"{n} {d['mean_degree']:5.2f} ({d['units']:3d} units)"
                                                       for n, d in deg.items()))
        out.append({"t": t, "w": w, "e": e, "part": part, "degree": deg})
    return out


def draw(man: HeterogeneousManifold, snaps: list[dict], units: int, azim: float = -66, elev: float = 24,
         zoom: float = 0.93):
    """Six panels in three rows of two.

    A 3-D axes draws into a square, and the manifold (6.1 x 1.1 x 1.1) is a long
    strip: each panel's square is as wide as its cell and overlaps the rows above
    and below (transparent, axes off), so that the strip fills the cell's width.
    """
    import matplotlib.pyplot as plt

    cols, rows, width, row_h, top, label = 2, 3, 13.0, 2.95, 0.55, 0.3
    height = rows * row_h + top
    fig = plt.figure(figsize=(width, height))
    side = width / cols
    for k, s in enumerate(snaps):
        r, c = divmod(k, cols)
        cx, cy = (c + 0.5) * side, height - top - (r + 0.5) * row_h - label / 2
        ax = fig.add_axes(((cx - side / 2) / width, (cy - side / 2) / height, side / width, side / height),
                          projection="3d")
        ax.set_facecolor("none")
        draw_manifold(ax, man)
        w, e = s["w"], s["e"]
        for sg in w[e]:
            ax.plot(sg[:, 0], sg[:, 1], sg[:, 2], color="k", lw=0.5)
        ax.scatter(w[:, 0], w[:, 1], w[:, 2], s=8, color="tab:red", depthshade=False)
        ax.set_xlim(0, 6.1)
        ax.set_ylim(-0.05, 1.05)
        ax.set_zlim(-0.05, 1.05)
        ax.set_box_aspect((6.1, 1.1, 1.1), zoom=zoom)
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()
        fig.text((c * side + 0.3) / width, (height - top - r * row_h) / height, f"t = {s['t']:,}  ({len(e)} edges)",
                 fontsize=11, va="top")
    fig.suptitle(f"Topology representing network (neural gas + competitive Hebbian rule), {units} units: "
                 "box, rectangle, line, circle", fontsize=12, y=1 - 0.2 / height)
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "50 units, snapshots up to 2,000 steps, 20,000 test samples")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    units, snapshots, n_test = UNITS, SNAPSHOTS, 400_000
    if args.quick:
        units, snapshots, n_test = 50, (0, 250, 500, 1000, 1500, 2000), 20_000

    man = HeterogeneousManifold()
    snaps = train(man, args.seed, snapshots, units)
    last = snaps[-1]
    w, e, part = last["w"], last["e"], last["part"]
    x = man.sample(n_test, np.random.default_rng(12345))
    p, r = edge_precision_recall(e, induced_delaunay_edges(w, x))
    cross = int(np.sum(part[e[:, 0]] != part[e[:, 1]]))
    te = graph_topographic_error(w, e, x[:100_000])
    print(f"against the induced Delaunay graph: precision {p:.3f}, recall {r:.3f}; "
          f"edges between parts {cross}; topographic error {te:.4f}")
    save(draw(man, snaps, units), NAME,
         {"config": {"units": units, "snapshots": list(snapshots), "test_samples": n_test, "test_seed": 12345},
          "seed": args.seed, "edge_precision": float(p), "edge_recall": float(r), "edges_between_parts": cross,
          "topographic_error": float(te),
          "snapshots": [{"t": s["t"], "edges": int(len(s["e"])), "parts": s["degree"]} for s in snaps]}, args.out)
    print(f"wrote {args.out / NAME}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
