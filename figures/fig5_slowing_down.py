"""Critical slowing-down below the buckling threshold (Schulten & Zeller Fig. 5), measured against
the linearised averaged dynamics.

Usage::

    python figures/fig5_slowing_down.py [--seeds 12] [--quick] [--out DIR]

The 2-D -> 3-D problem of ``scenes/phase_buckling.toml`` (32x32 torus, sigma_h = 2, z uniform
on [-s, s], truncate 4): at s = 0.5 ... 0.95 s* a bulge z(r) = a0 cos(k.r) is imposed on the
flat sheet, k the torus mode nearest k* = sqrt(2)/sigma_h (n = (3, 2), |k| = 0.708), and its
amplitude (cortexsim.analysis.relaxation.mode_projection) is followed at constant eps
(cortexsim.sweeps.relaxation.bulge_decay).  The seed-mean decay is fitted with
a0 exp(-t / tau) and compared with the lattice theory (docs/phase_transition.md)

    tau = N / (eps (H0 - zeta K2(k) h_hat(k))),  zeta = s^2 / 3,

which diverges at the lattice threshold.  Each point's runs are kept in
``runs/fig5_slowing_down/`` and reused.  The fold-survival table of the critical-period
protocol is taken from ``fig5_irreversibility.json`` in the same output folder (run that
figure first).

Writes ``<out>/fig5_slowing_down.png`` and ``fig5_slowing_down.json``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from cortexsim.viz.figure_output import figure_name, figure_parser, load, save, work_dir

NAME = figure_name(__file__)
SIGMA_H, L, TRUNCATE = 2.0, 32, 4.0
RATIOS = (0.5, 0.65, 0.8, 0.9, 0.95)
CONFIG = {"epsilon": 0.001, "amplitude": 0.1, "run_over_tau_theory": 2.0, "samples_per_tau": 40}
QUICK = {"ratios": (0.5, 0.8), "seeds": 2, "epsilon": 0.01, "amplitude": 0.1, "run_over_tau_theory": 2.0,
         "samples_per_tau": 20}


def point_runs(ratio: float, seeds: int, cfg: dict, cache: Path | None):
    """bulge_decay at s = ratio s*, run for run_over_tau_theory tau_theory; reused from ``cache``."""
    from cortexsim.io import atomic_save_npz, load_npz, make_dir
    from cortexsim.sweeps.protocols import theory_s_star
    from cortexsim.sweeps.relaxation import BulgeDecay, bulge_decay, input_variance
    from cortexsim.analysis import relaxation as rx

    s = ratio * theory_s_star(SIGMA_H)
    n = rx.nearest_mode(math.sqrt(2) / SIGMA_H, (L, L))
    tau = rx.relaxation_time(n, input_variance(s, "uniform"), SIGMA_H, cfg["epsilon"], (L, L), TRUNCATE)
    every = max(100, int(tau / cfg["samples_per_tau"]) // 100 * 100)
    steps = every * int(math.ceil(cfg["run_over_tau_theory"] * tau / every))
    key = {"ratio": ratio, "seeds": seeds, "epsilon": cfg["epsilon"], "amplitude": cfg["amplitude"],
           "steps": steps, "every": every, "sigma_h": SIGMA_H, "L": L, "truncate": TRUNCATE}
    path = None if cache is None else cache / f"bulge_{ratio:.3f}.npz"
    if path is not None and path.is_file():
        arrays, meta = load_npz(path)
        if meta == key:
            return BulgeDecay(s, n, cfg["amplitude"], arrays["t"], arrays["a"], tau)
    run = bulge_decay(s, SIGMA_H, cfg["epsilon"], L, n, cfg["amplitude"], steps, every, range(seeds),
                      truncate=TRUNCATE)
    if path is not None:
        make_dir(cache)
        atomic_save_npz(path, key, t=run.t, a=run.a)
    return run


def continuum_tau(ratio: float, epsilon: float) -> float:
    """The continuum formula's tau (2 pi sigma^2 for H0, k^2 for K2, no truncation), for comparison."""
    from cortexsim.analysis import relaxation as rx
    from cortexsim.sweeps.protocols import theory_s_star

    n = rx.nearest_mode(math.sqrt(2) / SIGMA_H, (L, L))
    k = float(np.linalg.norm(rx.mode_wavevector(n, (L, L))))
    zeta = (ratio * theory_s_star(SIGMA_H)) ** 2 / 3
    h0 = 2 * math.pi * SIGMA_H ** 2
    return L * L / (epsilon * h0 * (1 - zeta * k ** 2 * math.exp(-SIGMA_H ** 2 * k ** 2 / 2)))


def lattice_s_star() -> float:
    """Smallest s at which any torus mode stops decaying: s*_lattice = sqrt(3 min_n zeta_n)."""
    from cortexsim.analysis import relaxation as rx

    zetas = [rx.mode_threshold_variance((a, b), SIGMA_H, (L, L), TRUNCATE)
             for a in range(L // 2 + 1) for b in range(a + 1) if (a, b) != (0, 0)]
    return math.sqrt(3 * min(z for z in zetas if z > 0))


def plot(points: list[dict], runs: list, cfg: dict):
    import matplotlib.pyplot as plt
    from cortexsim.sweeps.protocols import theory_s_star

    fig, (a, b, c) = plt.subplots(1, 3, figsize=(17, 5.2), constrained_layout=True)
    cmap = plt.get_cmap("viridis")
    for i, (p, run) in enumerate(zip(points, runs)):
        col = cmap(i / max(1, len(points) - 1))
        mean = run.a.mean(axis=0) / run.a0
        se = run.a.std(axis=0, ddof=1) / math.sqrt(run.a.shape[0]) / run.a0 if run.a.shape[0] > 1 else 0 * mean
        x = run.t / p["tau_theory"]
        a.fill_between(x, np.maximum(mean - se, 1e-3), mean + se, color=col, alpha=0.25, lw=0)
        a.plot(x, np.maximum(mean, 1e-3), color=col, lw=1.2, label=f"s = {p['s_over_sstar']:.2f} s*")
    xs = np.linspace(0, cfg["run_over_tau_theory"], 50)
    a.plot(xs, np.exp(-xs), "k--", lw=1, label="theory e^(−t/τ)")
    a.axvline(1.5, color="0.5", ls=":", lw=1)
    a.set_yscale("log")
    a.set_ylim(0.05, 1.3)
    a.set_xlabel("t / τ_theory(s)")
    a.set_ylabel("mode amplitude / a₀ (mean over seeds ± s.e.)")
    a.set_title(f"decay of an imposed bulge a₀ cos(k·r), a₀ = {cfg['amplitude']}, ε = {cfg['epsilon']}\n"
                "(dotted: end of the fit window, mean > e^(−1.5) a₀)")
    a.legend(fontsize=8)
    r = np.array([p["s_over_sstar"] for p in points])
    tm = np.array([p["tau_measured"] for p in points])
    te = np.array([p["tau_measured_err"] for p in points])
    s_lat = lattice_s_star() / theory_s_star(SIGMA_H)
    rr = np.linspace(0.3, min(0.99 * s_lat, 0.985), 200)
    from cortexsim.analysis import relaxation as rx
    from cortexsim.sweeps.relaxation import input_variance

    n = rx.nearest_mode(math.sqrt(2) / SIGMA_H, (L, L))
    th = [rx.relaxation_time(n, input_variance(x * theory_s_star(SIGMA_H), "uniform"), SIGMA_H, cfg["epsilon"],
                             (L, L), TRUNCATE) for x in rr]
    b.plot(rr, th, "-", color="C1", label="lattice theory (truncated kernel, lattice Laplacian)")
    b.plot(rr, [continuum_tau(x, cfg["epsilon"]) for x in rr], "--", color="0.5",
           label="continuum formula (2πσ², k²)")
    b.errorbar(r, tm, te, fmt="o", color="C0", capsize=3, label=f"measured ({runs[0].a.shape[0]} seeds)")
    b.axvline(s_lat, color="C1", ls=":", lw=1, label=f"lattice s* = {s_lat:.3f} s*")
    b.axvline(1.0, color="k", ls="--", lw=1)
    b.set_yscale("log")
    b.set_xlabel("s / s*  (s* = √(3e/2) σ_h)")
    b.set_ylabel("relaxation time τ (steps)")
    b.set_title(f"critical slowing-down, mode n = {tuple(n)}, |k| = "
                f"{float(np.linalg.norm(rx.mode_wavevector(n, (L, L)))):.3f}")
    b.legend(fontsize=8)
    ratio = tm / np.array([p["tau_theory"] for p in points])
    c.errorbar(r, ratio, te / np.array([p["tau_theory"] for p in points]), fmt="o", capsize=3, color="C0")
    c.axhline(1.0, color="C1")
    c.axhspan(0.85, 1.15, color="C1", alpha=0.12, label="± 15 %")
    c.set_xlabel("s / s*")
    c.set_ylabel("τ measured / τ theory")
    c.set_title("measured against the lattice prediction")
    c.legend(fontsize=8)
    fig.suptitle(f"Relaxation of the flat sheet below threshold, σ_h = {SIGMA_H:g}, {L}×{L} torus")
    return fig


def main(argv: list[str] | None = None) -> int:
    from cortexsim.analysis import relaxation as rx

    ap = figure_parser(__file__, __doc__, f"{len(QUICK['ratios'])} points x {QUICK['seeds']} seeds at "
                                          f"eps = {QUICK['epsilon']}")
    ap.add_argument("--seeds", type=int, default=12)
    args = ap.parse_args(argv)
    cfg = dict(QUICK) if args.quick else dict(CONFIG, ratios=RATIOS, seeds=args.seeds)
    cache = work_dir(__file__, args.out, args.quick)
    points, runs = [], []
    for ratio in cfg["ratios"]:
        run = point_runs(ratio, cfg["seeds"], cfg, cache)
        fit = rx.fit_relaxation(run.t, run.a, run.a0)
        points.append({"s_over_sstar": ratio, "s": run.s, "tau_measured": fit.tau, "tau_measured_err": fit.tau_err,
                       "tau_theory": run.tau_theory, "tau_continuum_formula": continuum_tau(ratio, cfg["epsilon"]),
                       "ratio": fit.tau / run.tau_theory, "fit_window_steps": fit.t_max, "n_seeds": fit.n_seeds})
        runs.append(run)
        print(f"s = {ratio:.2f} s*: tau {fit.tau:9.0f} +- {fit.tau_err:7.0f}, theory {run.tau_theory:9.0f} "
              f"(ratio {fit.tau / run.tau_theory:.3f}; continuum formula {continuum_tau(ratio, cfg['epsilon']):9.0f})",
              flush=True)
    irr = load("fig5_irreversibility", args.out)
    cp = (irr or {}).get("critical_period")
    if cp is None:
        print("fig5_irreversibility.json has no critical_period table in this folder: run that figure first")
    n = rx.nearest_mode(math.sqrt(2) / SIGMA_H, (L, L))
    config = {"sheet": [L, L], "sigma_h": SIGMA_H, "truncate": TRUNCATE, "z_mode": "uniform", "mode": list(n),
              "preset": "phase_buckling.toml", **{k: (list(v) if isinstance(v, tuple) else v) for k, v in cfg.items()}}
    meta = {"config": config, "seed": list(range(cfg["seeds"])), "points": points,
            "s_star": math.sqrt(1.5 * math.e) * SIGMA_H, "s_star_lattice": lattice_s_star(),
            "fold_survival": None if cp is None else cp["fold_survival"],
            "fold_survival_source": None if cp is None else "fig5_irreversibility.json (critical_period)",
            "unwinding_fit": None if cp is None else cp["unwinding_fit"]}
    save(plot(points, runs, cfg), NAME, meta, args.out)
    print(json.dumps(points, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
