"""Irreversibility of the buckling transition (Schulten & Zeller Fig. 5): which protocols keep the pattern.

Usage::

    python figures/fig5_irreversibility.py [--seeds 2] [--fold-seeds 4] [--replot] [--quick] [--out DIR]

Three protocols on a 32x32 torus, the first two a sheet that crossed the threshold and was
brought back below it, against one that never crossed (cortexsim.sweeps.protocols.segments):

* ``ocular``: binary z = +-z0 (ocular dominance), constant sigma_h = 2, eps = 0.01:
  1.1 z* for 300k steps, then 0.97 z* for 400k; control at 0.97 z* throughout.
  The transition is weakly first order (docs/phase_transition.md), so just below z*
  the columns persist: a hysteresis window.
* ``folds``: z uniform on [-s, s], sigma_h annealed 6 -> 1 (eq. [10]) at s = 2.5 s*(1),
  then held, then s = 0.8 s*(sigma_h = 1); control at 0.8 s*(1) throughout.  The folds
  (order_parameters.fold_count) unfold again: no persistence.
* ``critical_period``: z uniform, sigma_h = 1, s = 2.5 s* with eps annealed (60k steps at
  0.05, then halving every 40k, eq. [8]); at eps = 0.05, 0.025, ..., 0.0016 s is lowered to
  0.8 s* and training goes on at that eps for 250k steps (cortexsim.sweeps.relaxation.
  critical_period): fold survival and unwinding time against eps at the drop, and the
  exponent of unwinding time ~ eps^alpha (the averaged dynamics runs on eps t: alpha = -1).

Writes ``<out>/fig5_irreversibility.png`` and ``fig5_irreversibility.json``; the runs are kept in
``runs/fig5_irreversibility/runs.pkl`` for ``--replot``.
"""

from __future__ import annotations

import json
import pickle

import numpy as np

from cortexsim.errors import ConfigError
from cortexsim.io import atomic_write_bytes, make_dir
from cortexsim.viz.figure_output import figure_name, figure_parser, save, work_dir

NAME = figure_name(__file__)
EVERY = 5000
QUICK_SCALE = 0.01      # --quick: every segment (and the snapshot interval) 100x shorter
EPS_DROPS = (0.05, 0.025, 0.0125, 0.00625, 0.003125, 0.0015625)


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


def critical_period_runs(seeds: list[int], scale: float = 1.0) -> list[list]:
    """cortexsim.sweeps.relaxation.critical_period for each seed (sigma_h = 1, 2.5 s* -> 0.8 s*)."""
    from cortexsim.sweeps.relaxation import critical_period

    n = (lambda steps: max(2, int(steps * scale)))
    return [critical_period(EPS_DROPS, sigma_h=1.0, plateau_steps=n(60_000), anneal_steps_per_halving=n(40_000),
                            steps_after=n(250_000), every=n(2000), seed=seed) for seed in seeds]


def survival_table(runs: list[list], seeds: list[int]) -> list[dict]:
    """One row per (eps at the drop, seed): folds (>= 2 reversed plaquettes) and the reversed
    fraction just before the drop and at the end, and the unwinding time (None: folds remain)."""
    return [{"eps_at_drop": r.eps_at_drop, "seed": seed, "step_at_drop": r.step_at_drop,
             "folds_before": r.folds_before, "folds_after": r.folds_after,
             "reversed_fraction_before": r.fraction_before, "reversed_fraction_after": r.fraction_after,
             "unwinding_steps": r.unwinding_steps, "steps_after": int(r.t[-1])}
            for seed, run in zip(seeds, runs) for r in run]


def unwinding_exponent(table: list[dict]) -> dict:
    """Least-squares fit log T = alpha log eps + c over the drops that had folds and lost them
    (T the unwinding time); censored drops (folds left) are counted apart."""
    pts = [(r["eps_at_drop"], r["unwinding_steps"]) for r in table
           if r["folds_before"] > 0 and r["unwinding_steps"] is not None and r["unwinding_steps"] > 0]
    censored = sum(1 for r in table if r["folds_before"] > 0 and r["unwinding_steps"] is None)
    out = {"n_points": len(pts), "n_censored": censored, "alpha": None, "alpha_err": None}
    if len({e for e, _ in pts}) >= 2 and len(pts) >= 3:
        x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
        (a, c), cov = np.polyfit(x, y, 1, cov=True)
        out.update(alpha=float(a), alpha_err=float(np.sqrt(cov[0, 0])), log_prefactor=float(c),
                   eps_times_T_median=float(np.median(np.exp(x + y))))
    return out


def summarise(runs: dict, last: int) -> dict:
    c, n = runs["crossed"], runs["never"]
    lc, ln = c.z[c.segment == last], n.z[n.segment == last]
    return {"crossed_static_quarters": static_quarters(lc), "never_static_quarters": static_quarters(ln),
            "crossed_folds_max_before": int(c.folds[c.segment < last].max()),
            "crossed_folds_end": int(c.folds[-1]), "never_folds_max": int(n.folds.max())}


def plot(ocular: list[dict], folds: dict, cp_runs: list[list], table: list[dict], fit: dict, scale: float = 1.0):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(18, 9), constrained_layout=True)
    a, b, c = axes[0]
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
    for key, col in (("crossed", "C3"), ("never", "C0")):
        t = folds[key]
        lab = "2.5 s*(σ_f) while σ_h 6 → 1, then 0.8 s*(σ_f)" if key == "crossed" else "0.8 s*(σ_f) throughout"
        c.plot(t.steps, t.folds, color=col, label=lab)
    c.axvline(100_000 * scale, color="0.5", ls="-.", lw=1)
    c.axvline(150_000 * scale, color="k", ls=":", lw=1)
    c.set_xlabel("training step")
    c.set_ylabel("folds (fold_count, ≥ 2 plaquettes)")
    c.set_title("2-D → 3-D, σ_h 6 → 1 (eq. 10), ε = 0.02: folds unfold\n"
                "after s is lowered (dash-dot: annealing ends; dotted: s lowered)")
    c.legend(fontsize=8)
    d, e, f = axes[1]
    eps = sorted({r.eps_at_drop for r in cp_runs[0]}, reverse=True)
    cmap = plt.get_cmap("viridis")
    for i, ep in enumerate(eps):
        rs = [r for run in cp_runs for r in run if r.eps_at_drop == ep]
        mean = np.mean([r.folds for r in rs], axis=0)
        col = cmap(i / max(1, len(eps) - 1))
        d.plot(rs[0].t, mean, color=col, label=f"ε = {ep:.4g} at the drop")
        e.plot(ep * rs[0].t, mean, color=col)
    d.set_xlabel("steps after s is lowered to 0.8 s*")
    d.set_ylabel(f"folds (mean of {len(cp_runs)} seeds)")
    d.set_title("Critical period: σ_h = 1, 2.5 s* with ε annealed, s lowered at different ε;\n"
                "training goes on at that ε")
    d.legend(fontsize=8)
    e.set_xscale("log")
    e.set_xlabel("ε × steps after the drop")
    e.set_ylabel("folds (mean over seeds)")
    e.set_title("the same against ε t: the averaged dynamics runs on ε t")
    done = [r for r in table if r["folds_before"] > 0 and r["unwinding_steps"] is not None and r["unwinding_steps"] > 0]
    cens = [r for r in table if r["folds_before"] > 0 and r["unwinding_steps"] is None]
    f.loglog([r["eps_at_drop"] for r in done], [r["unwinding_steps"] for r in done], "o", color="C0",
             label="unwinding time (folds gone for good)")
    if cens:
        f.loglog([r["eps_at_drop"] for r in cens], [r["steps_after"] for r in cens], "^", color="C3", ms=8,
                 label="folds survive the whole run (lower bound)")
    if fit["alpha"] is not None:
        xs = np.array([min(eps), max(eps)])
        f.loglog(xs, np.exp(fit["log_prefactor"]) * xs ** fit["alpha"], "-", color="C1",
                 label=f"fit T ∝ ε^α: α = {fit['alpha']:.2f} ± {fit['alpha_err']:.2f}")
        f.loglog(xs, fit["eps_times_T_median"] / xs, ":", color="k", label="T ∝ 1/ε")
    from matplotlib.ticker import NullFormatter

    f.xaxis.set_minor_formatter(NullFormatter())    # the decade labels only: minor ones overlap
    f.set_xlabel("ε at the drop")
    f.set_ylabel("steps until no fold is left")
    f.set_title("fold survival against plasticity at the drop")
    f.legend(fontsize=8)
    return fig


def main(argv: list[str] | None = None) -> int:
    from cortexsim.sweeps.protocols import theory_s_star

    ap = figure_parser(__file__, __doc__, f"every segment {1 / QUICK_SCALE:.0f}x shorter, 1 seed")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--fold-seeds", type=int, default=4)
    ap.add_argument("--replot", action="store_true", help="redraw from the runs the last run stored "
                                                          "(runs/fig5_irreversibility/runs.pkl)")
    args = ap.parse_args(argv)
    scale = QUICK_SCALE if args.quick else 1.0
    if args.quick:
        args.seeds, args.fold_seeds = 1, 1
    cp_seeds = list(range(args.fold_seeds))
    cache = work_dir(__file__, args.out, args.quick) / "runs.pkl"
    key = {"seeds": args.seeds, "fold_seeds": args.fold_seeds, "scale": scale, "eps_drops": list(EPS_DROPS)}
    if args.replot:
        if not cache.is_file():
            raise ConfigError("--replot", f"no stored runs in {cache}: run without --replot first")
        stored = pickle.loads(cache.read_bytes())
        if stored["key"] != key:
            raise ConfigError("--replot", f"the stored runs are for {stored['key']}, not {key}")
        ocular, fr, cp = stored["ocular"], stored["folds"], stored["critical_period"]
    else:
        ocular = [ocular_runs(seed, scale) for seed in range(1, args.seeds + 1)]
        fr = fold_runs(3, scale)
        cp = critical_period_runs(cp_seeds, scale)
        make_dir(cache.parent)
        atomic_write_bytes(cache, pickle.dumps({"key": key, "ocular": ocular, "folds": fr, "critical_period": cp}))
    table = survival_table(cp, cp_seeds)
    fit = unwinding_exponent(table)
    summary = {"ocular": {"protocol": "binary z, sigma_h=2, eps=0.01: 1.1 z* (300k) -> 0.97 z* (400k); "
                                      "never: 0.97 z* (700k)", "z_star": ocular[0]["p_star"],
                          "seeds": [summarise(r, 1) for r in ocular]},
               "folds": {"protocol": "z uniform, eps=0.02, sigma 6->1 over 100k at 2.5 s*(1), 50k at sigma 1, "
                                     "then 0.8 s*(1) for 200k; never: 0.8 s*(1) throughout", "s_star_final": fr["p_star"],
                         **summarise(fr, 2)},
               "critical_period": {"protocol": "z uniform, sigma_h=1, 32x32 torus, s=2.5 s*: 60k steps at eps=0.05, "
                                               "then eps halving every 40k; at each eps_at_drop s -> 0.8 s* and "
                                               "250k more steps at that eps; folds = regions of >= 2 reversed "
                                               "plaquettes, counted every 2000 steps",
                                   "s_star": theory_s_star(1.0), "fold_survival": table, "unwinding_fit": fit}}
    save(plot(ocular, fr, cp, table, fit, scale), NAME,
         {"config": {"sheet": [32, 32], "snapshot_every": int(EVERY * scale), "step_scale": scale,
                     "eps_drops": list(EPS_DROPS)},
          "seed": {"ocular": list(range(1, args.seeds + 1)), "folds": 3, "critical_period": cp_seeds},
          **summary}, args.out)
    print(json.dumps({k: v for k, v in summary.items() if k != "critical_period"}, indent=2))
    print(json.dumps(fit, indent=2))
    for r in table:
        print(f"eps {r['eps_at_drop']:.4g} seed {r['seed']}: folds {r['folds_before']} -> {r['folds_after']} "
              f"(reversed {r['reversed_fraction_before']:.3f} -> {r['reversed_fraction_after']:.3f}), "
              f"unwinding {r['unwinding_steps']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
