"""Fig. 2 of Schulten & Zeller: a "computer mouse" maps a room with obstacles and plans a path.

The mouse explores by random walk; its successive positions train a topology
representing network (neural gas + competitive Hebbian rule, 600 units).  The
graph, the induced Delaunay triangulation of the free space, then plans the
shortest path from the mouse (lower left) to the target (circle): Dijkstra on
the graph, shortened by string-pulling inside the graph's triangles.  The
length is compared with the true shortest path (visibility graph).

    python figures/fig2_mouse.py [--seed 0] [--units 600] [--steps 300000] [--quick] [--out DIR]
"""

from __future__ import annotations

import numpy as np

from cortexsim.graph import path_length, shortest_path, smooth_path
from cortexsim.manifolds import MouseRoom
from cortexsim.models.trn import TopologyRepresentingNetwork
from cortexsim.viz.figure_output import figure_name, figure_parser, save

NAME = figure_name(__file__)

START, TARGET = np.array([0.05, 0.05]), np.array([0.92, 0.92])


def main(argv: list[str] | None = None) -> int:
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    ap = figure_parser(__file__, __doc__, "60 units, 5,000 steps")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--units", type=int, default=600)
    ap.add_argument("--steps", type=int, default=300_000)
    args = ap.parse_args(argv)
    if args.quick:
        args.units, args.steps = 60, 5_000

    room = MouseRoom()
    walk = room.random_walk(args.steps, np.random.default_rng(args.seed), step=0.05, start=START)
    trn = TopologyRepresentingNetwork(args.units, n_steps=len(walk), random_state=args.seed)
    trn.partial_fit(walk)
    w, e = trn.cluster_centers_, trn.edges_
    path, graph_len = shortest_path(w, e, START, TARGET)
    route = smooth_path(w, e, np.vstack([START, w[path], TARGET]))
    true_len = room.shortest_path_length(START, TARGET)
    crossing = int(sum(not room.segment_is_free(w[i], w[j]) for i, j in e))
    graph_free = bool(room.path_is_free(np.vstack([START, w[path], TARGET])))
    numbers = {"edges": int(len(e)), "edges_crossing_an_obstacle": crossing, "true_path_length": float(true_len),
               "graph_path_length": float(graph_len), "graph_path_ratio": float(graph_len / true_len),
               "graph_path_free": graph_free, "smoothed_path_length": float(path_length(route)),
               "smoothed_path_ratio": float(path_length(route) / true_len),
               "smoothed_path_free": bool(room.path_is_free(route))}
    print(f"{len(e)} edges, {crossing} crossing an obstacle")
    print(f"true shortest path {true_len:.4f}; graph path {graph_len:.4f} "
          f"(ratio {graph_len / true_len:.3f}, free: {graph_free}); "
          f"smoothed {path_length(route):.4f} (ratio {path_length(route) / true_len:.3f}, "
          f"free: {room.path_is_free(route)})")

    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    for ax in axes:
        for x0, y0, x1, y1 in room.obstacles:
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.3"))
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0].plot(*walk[:20_000].T, lw=0.3, color="tab:blue")
    axes[0].set_title(f"random walk of the mouse (first {min(20_000, len(walk)):,} of "
                      f"{len(walk):,} positions)", fontsize=10)
    seg = w[e]
    axes[1].plot(seg[:, :, 0].T, seg[:, :, 1].T, color="0.55", lw=0.4)
    axes[1].plot(*w.T, ".", ms=3, color="k")
    axes[1].plot(*np.vstack([START, w[path], TARGET]).T, color="tab:orange", lw=1.2, label="graph path")
    axes[1].plot(*route.T, color="tab:red", lw=2.0, label="smoothed")
    axes[1].plot(*START, "s", color="tab:green", ms=8)
    axes[1].add_patch(Circle(TARGET, 0.025, fill=False, lw=2, color="tab:red"))
    axes[1].legend(loc="lower right", fontsize=8)
    axes[1].set_title(f"learned graph ({args.units} units); path {path_length(route):.3f} "
                      f"vs true {true_len:.3f}", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    save(fig, NAME, {"config": {"units": args.units, "steps": args.steps, "walk_step": 0.05,
                                "start": START.tolist(), "target": TARGET.tolist()},
                     "seed": args.seed, **numbers}, args.out)
    print(f"wrote {args.out / NAME}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
