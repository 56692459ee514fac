"""Irreversibility of the buckling transition (Schulten & Zeller Fig. 5): which protocols keep the pattern.

Usage::

    python figures/fig5_irreversibility.py [--seeds 2] [--quick] [--out DIR]

Two protocols on a 32x32 torus, each a sheet that crossed the threshold and was brought
back below it, against one that never crossed (cortexsim.sweeps.protocols.segments):

* ``ocular``: binary z = +-z0 (ocular dominance), constant sigma_h = 2, eps = 0.01:
  1.1 z* for 300k steps, then 0.97 z* for 400k; control at 0.97 z* throughout.
  The transition is weakly first order (docs/phase_transition.md), so just below z*
  the columns persist: a hysteresis window.
* ``folds``: z uniform on [-s, s], sigma_h annealed 6 -> 1 (eq. [10]) at s = 2.5 s*(1),
  then held, then s = 0.8 s*(sigma_h = 1); control at 0.8 s*(1) throughout.  The folds
  (order_parameters.fold_count) unfold again: no persistence.

Writes ``<out>/fig5_irreversibility.png`` and ``fig5_irreversibility.json``.
"""

from __future__ import annotations

import json

import numpy as np

from cortexsim.viz.figure_output import figure_name, figure_parser, save

NAME = figure_name(__file__)
EVERY = 5000
QUICK_SCALE = 0.01      # --quick: every segment (and the snapshot interval) 100x shorter


def static_quarters(z: np.ndarray) -> list[float]:
    """rms of the time-averaged z over the four quarters of a segment: constant for a
    stationary (persistent) pattern, falling for one that relaxes."""
    from cortexsim.analysis import order_parameters as op

    q = len(z) // 4
    return [op.columnar_rms(z[i * q:(i + 1) * q].mean(axis=0)) for i in range(4)]


def ocular_runs(seed: int, scale: float = 1.0) -> dict:
    from cortexsim.sweeps.protocols import Segment, segments, theory_s_star

    n = (lambda steps: int(steps * scale))
    zs = theory_s_star(2.0, "binary")
    hi, lo = 1.1 * zs, 0.97 * zs
    crossed = segments([Segment(hi, n(300_000), 2.0, 0.01), Segment(lo, n(400_000), 2.0, 0.01)],
                       every=n(EVERY), seed=seed, z_mode="binary")
    never = segments([Segment(lo, n(300_000), 2.0, 0.01), Segment(lo, n(400_000), 2.0, 0.01)],
                     every=n(EVERY), seed=seed, z_mode="binary")
    return {"p_star": zs, "crossed": crossed, "never": never}


def fold_runs(seed: int, scale: float = 1.0) -> dict:
    from cortexsim.sweeps.protocols import Segment, segments, theory_s_star

    n = (lambda steps: int(steps * scale))
    s1 = theory_s_star(1.0)
    out = {"p_star": s1}
    for name, s_hi in (("crossed", 2.5 * s1), ("never", 0.8 * s1)):
        out[name] = segments([Segment(s_hi, n(100_000), (6.0, 1.0), 0.02), Segment(s_hi, n(50_000), 1.0, 0.02),
                              Segment(0.8 * s1, n(200_000), 1.0, 0.02)], every=n(EVERY), seed=seed,
                             z_mode="uniform")
    return out


def summarise(runs: dict, last: int) -> dict:
    c, n = runs["crossed"], runs["never"]
    lc, ln = c.z[c.segment == last], n.z[n.segment == last]
    return {"crossed_static_quarters": static_quarters(lc), "never_static_quarters": static_quarters(ln),
            "crossed_folds_max_before": int(c.folds[c.segment < last].max()),
            "crossed_folds_end": int(c.folds[-1]), "never_folds_max": int(n.folds.max())}


def plot(ocular: list[dict], folds: dict, scale: float = 1.0):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(13, 7), constrained_layout=True)
    a, b = axes[0]
    for i, r in enumerate(ocular):
        for key, col in (("crossed", "C3"), ("never", "C0")):
            t = r[key]
            lab = ("1.1 z* then 0.97 z*" if key == "crossed" else "0.97 z* throughout") if i == 0 else None
            a.plot(t.steps, t.rms / r["p_star"], color=col, lw=1, ls="-" if i == 0 else "--", label=lab)
    a.axvline(300_000 * scale, color="k", ls=":", lw=1)
    a.set_ylabel("rms of z / z*")
    a.set_xlabel("training step")
    a.set_title("Ocular dominance (binary z), σ_h = 2, ε = 0.01: columns persist below z*\n"
                "(solid/dashed: two seeds; dotted: z lowered)")
    a.legend(fontsize=8)
    last = ocular[0]["crossed"]
    zc = last.z[last.segment == 1].mean(axis=0)
    im = b.imshow(zc, cmap="RdBu_r")
    fig.colorbar(im, ax=b, shrink=0.8, label="time-mean z")
    b.set_title("crossed run, seed 1: time-mean z at 0.97 z*")
    c, d = axes[1]
    for key, col in (("crossed", "C3"), ("never", "C0")):
        t = folds[key]
        lab = "2.5 s*(σ_f) while σ_h 6 → 1, then 0.8 s*(σ_f)" if key == "crossed" else "0.8 s*(σ_f) throughout"
        c.plot(t.steps, t.rms / folds["p_star"], color=col, label=lab)
        d.plot(t.steps, t.folds, color=col, label=lab)
    for ax in (c, d):
        ax.axvline(100_000 * scale, color="0.5", ls="-.", lw=1)
        ax.axvline(150_000 * scale, color="k", ls=":", lw=1)
        ax.set_xlabel("training step")
    c.set_ylabel("rms of z / s*(σ_f = 1)")
    c.set_title("2-D → 3-D, z uniform, σ_h annealed (eq. 10) to σ_f = 1, ε = 0.02\n"
                "(dash-dot: annealing ends; dotted: s lowered)")
    d.set_ylabel("folds (fold_count, ≥ 2 plaquettes)")
    d.set_title("the folds unfold after s is lowered: not persistent")
    c.legend(fontsize=8)
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, f"every segment {1 / QUICK_SCALE:.0f}x shorter, 1 seed")
    ap.add_argument("--seeds", type=int, default=2)
    args = ap.parse_args(argv)
    scale = QUICK_SCALE if args.quick else 1.0
    if args.quick:
        args.seeds = 1
    ocular = [ocular_runs(seed, scale) for seed in range(1, args.seeds + 1)]
    fr = fold_runs(3, scale)
    summary = {"ocular": {"protocol": "binary z, sigma_h=2, eps=0.01: 1.1 z* (300k) -> 0.97 z* (400k); "
                                      "never: 0.97 z* (700k)", "z_star": ocular[0]["p_star"],
                          "seeds": [summarise(r, 1) for r in ocular]},
               "folds": {"protocol": "z uniform, eps=0.02, sigma 6->1 over 100k at 2.5 s*(1), 50k at sigma 1, "
                                     "then 0.8 s*(1) for 200k; never: 0.8 s*(1) throughout", "s_star_final": fr["p_star"],
                         **summarise(fr, 2)}}
    save(plot(ocular, fr, scale), NAME, {"config": {"sheet": [32, 32], "snapshot_every": int(EVERY * scale),
                                                    "step_scale": scale},
                                         "seed": {"ocular": list(range(1, args.seeds + 1)), "folds": 3},
                                         **summary}, args.out)
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
