"""Fig. 5 of Schulten & Zeller: the flat -> buckled phase transition, measured against theory.

Usage::

    python figures/fig5_phase_transition.py [--seeds 2] [--steps 100000] [--num-cpus 2] [--quick] [--out DIR]
    python figures/fig5_phase_transition.py --growth-only   # just the linear-stability runs

Runs three sweeps on a local Ray cluster (kept in ``runs/fig5_phase_transition/<case>``;
rerunning resumes them) with sigma_h = 2 on a 32x32 torus, started flat:

* ``buckling``    2-D -> 3-D: z uniform on [-s, s]        theory s* = sqrt(3e/2) sigma_h
* ``orientation`` 5-D model, orientation specificity q    theory q* = sqrt(e) sigma_h
* ``ocular``      5-D model, binary ocular dominance z    theory z* = sqrt(e/2) sigma_h

and writes to ``--out`` (default ``figures/output/``), each picture with its JSON record:

* ``fig5_phase_transition.png``  order parameter and fluctuation variance against p/p*
  with the theory's threshold, the fitted amplitude law and the 1/(p*^2 - p^2) law;
  its ``.json`` holds every measured number;
* ``fig5_phase_transition_wavelength.png``  per-mode critical variances from the
  fluctuations below threshold, with the theory's 1/g(k) and the measured critical wavelength;
* ``fig5_phase_transition_growth_rate.png``  the flat state's linear stability measured
  directly: the growth/decay rate of a seeded critical mode against p^2, for all three
  cases, with the theory's rate; its zero is the instability point p* (``linear_stability``);
* ``fig5_phase_transition_sheet3d.png``  the sheet's grid in (x, y, z) above threshold
  (Schulten & Zeller's Fig. 5).

Irreversibility (hysteresis) is in ``figures/fig5_irreversibility.py``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cortexsim.viz.figure_output import figure_name, figure_parser, load, save, work_dir, write_record

NAME = figure_name(__file__)
SIGMA_H = 2.0
RATIOS = (0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6)
#: --quick: fewer points, 1 seed, short runs (a smoke run: the fits are not meaningful)
QUICK = {"ratios": (0.6, 0.8, 0.9, 1.1, 1.2, 1.3), "steps": 3_000, "growth_ratios": (0.9, 1.1),
         "growth_steps": 4_000, "hysteresis_steps": 3_000}

# case -> (preset, swept path, theory p*, order-parameter column, fluctuation column,
#          input variance zeta(p) of the columnar dimension)
CASES = {
    "buckling": ("phase_buckling.toml", "features.z", math.sqrt(1.5 * math.e) * SIGMA_H, "z", lambda p: p * p / 3),
    "orientation": ("phase_orientation.toml", "features.q", math.sqrt(math.e) * SIGMA_H, "q", lambda p: p * p / 2),
    "ocular": ("phase_ocular.toml", "features.z", math.sqrt(math.e / 2) * SIGMA_H, "z", lambda p: p * p),
}
LABEL = {"buckling": "2-D → 3-D, z uniform on [−s, s]", "orientation": "5-D model: orientation q",
         "ocular": "5-D model: ocular dominance z (binary)\nweakly first order"}


def run_case(case: str, seeds: int, steps: int, num_cpus: int, sweeps: Path,
             ratios: tuple[float, ...] = RATIOS) -> list[dict]:
    """The sweep of one case over ``ratios`` x p*(theory), in ``sweeps/<case>`` (resumed if there)."""
    from cortexsim.presets import load_preset, with_overrides
    from cortexsim.sweeps import ParamAxis, run_sweep

    preset, path, p_star, _, _ = CASES[case]
    cfg = with_overrides(load_preset(preset), **{"train.n_steps": steps})
    axis = ParamAxis(path, tuple(round(r * p_star, 4) for r in ratios))
    res = run_sweep(cfg, [axis], seeds, sweeps / case, num_cpus=num_cpus, progress=True)
    for r in res.failed:
        print(f"  failed: {r['key']}: {r['error']}")
    return [dict(r, sweep_dir=str(sweeps / case)) for r in res.rows if r["status"] == "complete"]


AMPLITUDE_WINDOW = 1.3     # fit the amplitude on ordered points up to 1.3 p*_theory
# cases whose transition was measured to be first order (docs/phase_transition.md: columns made
# at 1.1 z* persist at 0.97 z* while a sheet never crossed stays flat; fig5_irreversibility)
FIRST_ORDER = {"ocular": "weakly first order: columns persist at 0.97 z*"}
ORDERED_FRACTION = 0.1     # "ordered" = static rms above 10 % of the sweep's largest


def ordered_window(p: np.ndarray, rms: np.ndarray, p_star_th: float) -> np.ndarray:
    """Points above threshold, chosen from the data (``order_parameters.ordered_points``):
    static rms above ORDERED_FRACTION of the sweep's largest (the flat state's largest, at
    0.95 p*, reaches 7-9 % of it) and p <= AMPLITUDE_WINDOW p*_theory, near onset."""
    from cortexsim.analysis import order_parameters as op

    return op.ordered_points(p, rms, AMPLITUDE_WINDOW * p_star_th, ORDERED_FRACTION)


def fit_amplitude(p: np.ndarray, rms: np.ndarray, p_star_th: float) -> tuple[float, float]:
    """Square-root law rms^2 = a (p^2 - p*^2) on the ordered points near onset; (p*, a)."""
    from cortexsim.analysis import order_parameters as op

    sel = ordered_window(p, rms, p_star_th)
    return op.fit_sqrt_onset(p[sel], rms[sel])


def fit_amplitude_landau(p: np.ndarray, rms: np.ndarray, p_star_th: float) -> tuple[float, float, float]:
    """p^2 = p*^2 + beta A^2 + gamma A^4 on the same points (``order_parameters.fit_landau_onset``)."""
    from cortexsim.analysis import order_parameters as op

    sel = ordered_window(p, rms, p_star_th)
    return op.fit_landau_onset(p[sel], rms[sel])


def fit_fluctuations(p: np.ndarray, power: np.ndarray, p_star_th: float) -> tuple[float, float]:
    """Critical-mode power P = C p^2 / (p*^2 - p^2) below threshold (p <= 0.95 p*_theory).

    The noise driving the mode is proportional to the input variance (so to p^2) and
    its restoring rate to 1 - p^2/p*^2 (docs/phase_transition.md): p^2 / P is linear in p^2.
    """
    sel = p <= 0.95 * p_star_th + 1e-9
    slope, icpt = np.polyfit(p[sel] ** 2, p[sel] ** 2 / power[sel], 1)
    return math.sqrt(-icpt / slope), -1 / slope


def static_rms(rows: list[dict], name: str) -> np.ndarray:
    """rms of the time-averaged columnar field of each run (recomputed from its snapshots)."""
    from cortexsim.analysis import order_parameters as op
    from cortexsim.sweeps.measure import COLUMNAR, late_snapshots

    out = []
    for r in rows:
        snaps = late_snapshots(Path(r["sweep_dir"]) / r["run_dir"])
        out.append(op.columnar_rms(np.mean([op.columnar_field(w, COLUMNAR[name]) for w in snaps], axis=0)))
    return np.array(out)


def onset_wavelength(rows: list[dict], case: str) -> dict:
    """Critical wavelength from the below-threshold fluctuation spectra (order_parameters.critical_modes)."""
    from cortexsim.analysis import order_parameters as op
    from cortexsim.sweeps.measure import COLUMNAR, late_snapshots

    _, path, p_star, name, zeta = CASES[case]
    below = [r for r in rows if r[path] <= 0.95 * p_star]
    zetas, spectra, k = [], [], None
    for r in below:
        snaps = late_snapshots(Path(r["sweep_dir"]) / r["run_dir"])
        k, P = op.shell_spectrum([op.columnar_field(w, COLUMNAR[name]) for w in snaps])
        zetas.append(zeta(r[path]))
        spectra.append(P)
    # average the seeds of each parameter value first
    uz = sorted(set(zetas))
    Pm = [np.mean([s for z, s in zip(zetas, spectra) if z == u], axis=0) for u in uz]
    band = (k > 0.4 * math.sqrt(2) / SIGMA_H) & (k < 2.0 * math.sqrt(2) / SIGMA_H)
    zk = op.critical_modes(uz, [P[band] for P in Pm])
    k_star, zeta_star = op.critical_wavenumber(k[band], zk)
    return {"k": k[band].tolist(), "zeta_k": zk.tolist(), "k_star": k_star, "zeta_star": zeta_star,
            "wavelength": 2 * math.pi / k_star}


def plot_transition(results: dict, rows_by_case: dict):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(14, 8), constrained_layout=True)
    for j, (case, res) in enumerate(results.items()):
        _, path, p_star, name, _ = CASES[case]
        rows = rows_by_case[case]
        p = np.array([r[path] for r in rows]) / p_star
        rms = np.array([r[f"{name}_rms"] for r in rows])
        static = np.array(res["static_rms"])
        var = np.array([r[f"{name}_mode_power"] for r in rows])
        ax = axes[0, j]
        ax.plot(p, rms, "o", ms=3, color="0.6", label="rms (late-phase mean, with fluctuations)")
        ax.plot(p, static, "o", ms=4, label="static order parameter (rms of time mean)")
        sel = ordered_window(p, static, 1.0)
        ax.plot(p[sel], static[sel], "o", ms=7, mfc="none", color="C1", label="points fitted")
        pm = res["p_star_sqrt_law"] / p_star
        xs = np.linspace(pm, AMPLITUDE_WINDOW, 100)
        if case in FIRST_ORDER:
            # a square-root law describes a supercritical branch only; drawn for comparison, grey
            ax.plot(xs, np.sqrt(res["amplitude_slope"] * p_star ** 2 * (xs ** 2 - pm ** 2)), ":", color="0.5",
                    label=f"√ law A² ∝ p² − p*² (p*/p*ₜₕ = {pm:.3f}), supercritical:\n"
                          f"does not apply here ({FIRST_ORDER[case]})")
        else:
            ax.plot(xs, np.sqrt(res["amplitude_slope"] * p_star ** 2 * (xs ** 2 - pm ** 2)), ":", color="C1",
                    label=f"fit A² ∝ p² − p*² (supercritical): p*/p*ₜₕ = {pm:.3f}")
        # next order, p^2 = p*^2 + beta A^2 + gamma A^4, drawn parametrically in A
        fit = res["amplitude_fit"]
        pl = res["p_star_amplitude"] / p_star
        A = np.linspace(0.0, static[sel].max() * 1.05, 200)
        xl = np.sqrt(np.maximum(pl ** 2 + (fit["beta"] * A ** 2 + fit["gamma"] * A ** 4) / p_star ** 2, 0.0))
        ax.plot(xl, A, "-", color="C3",
                label=f"fit p² = p*² + βA² + γA⁴: p*/p*ₜₕ = {pl:.3f}"
                      + (" (β < 0: first order)" if fit["beta"] < 0 else "")
                      + ("\n(only the stable part of a subcritical branch is seen)" if case in FIRST_ORDER else ""))
        ax.axvline(1.0, color="k", ls="--", lw=1, label="theory p*")
        ax.set_title(LABEL[case])
        ax.set_xlabel("p / p*(theory)")
        ax.set_ylabel(f"rms of {name} (lattice units)")
        ax.legend(fontsize=7 if case in FIRST_ORDER else 8, loc="upper left")
        ax = axes[1, j]
        fv = np.array([r[f"{name}_fluct_var"] for r in rows])
        ax.semilogy(p, fv, "^", ms=3, color="0.6", label="Var_t of the field (all modes)")
        ax.semilogy(p, var, "s", ms=4, color="C2", label="power of the critical modes |k| ≈ √2/σ_h")
        pf = res["p_star_fluctuations"] / p_star
        xs = np.linspace(p.min(), min(0.99, pf - 0.01), 100)
        ax.semilogy(xs, res["fluct_C"] * xs ** 2 / (pf ** 2 - xs ** 2), "-", color="C3",
                    label=f"fit C p²/(p*² − p²): p*/p*ₜₕ = {pf:.3f}")
        ax.axvline(1.0, color="k", ls="--", lw=1)
        ax.set_xlabel("p / p*(theory)")
        ax.set_ylabel("fluctuation power")
        ax.legend(fontsize=8)
    fig.suptitle(f"Flat → buckled transition, σ_h = {SIGMA_H:g}, 32×32 torus (dashed: linear-stability threshold)")
    return fig


def plot_wavelength(results: dict):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    lam_th = math.sqrt(2) * math.pi * SIGMA_H
    for i, (case, res) in enumerate(results.items()):
        w = res["onset"]
        k = np.array(w["k"])
        zk = np.array(w["zeta_k"])
        zeta_th = math.e / 2 * SIGMA_H ** 2
        ax.plot(2 * np.pi / k, zk / zeta_th, "o", ms=4, color=f"C{i}",
                label=f"{case}: λ* = {w['wavelength']:.2f}")
    kk = np.linspace(0.25, 1.5, 200)
    x = kk ** 2 * SIGMA_H ** 2 / 2
    ax.plot(2 * np.pi / kk, 1 / (x * np.exp(1 - x)), "k-", lw=1, label="theory ζ*/g(k)")
    ax.axvline(lam_th, color="k", ls="--", lw=1, label=f"theory λ* = √2 π σ_h = {lam_th:.2f}")
    ax.set_ylim(0.8, 3)
    ax.set_xlabel("mode wavelength (lattice units)")
    ax.set_ylabel("critical input variance ζ_k / ζ*(theory)")
    ax.set_title("Which mode goes unstable first (from fluctuations below threshold)")
    ax.legend(fontsize=8)
    return fig


GROWTH_RATIOS = (0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2)
GROWTH_CASE = {"buckling": "uniform", "orientation": "orientation", "ocular": "binary"}


def linear_stability(seeds: int = 4, ratios: tuple[float, ...] = GROWTH_RATIOS, steps: int = 40_000) -> dict:
    """Per case, the rate of the seeded mode n = (2, 3) (|k| = 0.708 = k* to 0.1 %) at
    p / p*_theory in GROWTH_RATIOS (eps = 0.01, A0 = 0.2, protocols.growth_rate), and the
    straight-line fit rate = a p^2 + b: p* = sqrt(-b / a) where the flat sheet loses
    stability.  Unlike the amplitude fit, this does not assume a supercritical
    (square-root) branch, so it also holds for a first-order transition."""
    from cortexsim.sweeps.protocols import growth_rate

    out = {}
    for case, mode in GROWTH_CASE.items():
        p_star = CASES[case][2]
        rows = [(r, sd, *(lambda g: (g.rate, g.rate_theory))(growth_rate(r * p_star, mode, amplitude=0.2,
                                                                          window=(0.3, 2.0), seed=sd,
                                                                          steps=steps)))
                for r in ratios for sd in range(seeds)]
        R = np.array(rows)
        a, b = np.polyfit((R[:, 0] * p_star) ** 2, R[:, 2], 1)
        a_th = float(np.polyfit((R[:, 0] * p_star) ** 2, R[:, 3], 1)[0])
        ps = math.sqrt(-b / a)
        out[case] = {"p_star_theory": p_star, "p_star_growth": ps, "rel_error": ps / p_star - 1,
                     "slope": float(a), "slope_theory": a_th, "ratio": R[:, 0].tolist(),
                     "rate": R[:, 2].tolist(), "rate_theory": R[:, 3].tolist()}
        print(f"  {case}: p* from growth rates {ps:.3f} ({ps / p_star - 1:+.1%}), slope/theory {a / a_th:.2f}")
    return out


def plot_growth_rate(ls: dict, seeds: int = 4):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.8), constrained_layout=True)
    for i, (case, r) in enumerate(ls.items()):
        x = np.array(r["ratio"]) ** 2
        ax.plot(x, np.array(r["rate"]) * 1e4, "o", ms=3, color=f"C{i}",
                label=f"{case}: p*/p*ₜₕ = {r['p_star_growth'] / r['p_star_theory']:.3f}")
        xs = np.linspace(x.min(), x.max(), 50)
        ax.plot(xs, (r["slope"] * xs * r["p_star_theory"] ** 2 - r["slope"] * r["p_star_growth"] ** 2) * 1e4,
                "-", color=f"C{i}", lw=1)
    rt = np.array(ls["ocular"]["rate_theory"])
    x = np.array(ls["ocular"]["ratio"]) ** 2
    ax.plot(x, rt * 1e4, "k--", lw=1, label="theory (ε 2πσ_h²/N)(ζ g(k)/ζ* − 1)")
    ax.axhline(0, color="0.5", lw=0.5)
    ax.axvline(1, color="k", ls=":", lw=1)
    ax.set_xlabel("(p / p*(theory))²")
    ax.set_ylabel("growth rate of the seeded mode k ≈ k* (10⁻⁴ per step)")
    ax.set_title("Flat state's linear stability, measured: a seeded mode grows or decays\n"
                 f"(σ_h = 2, 32×32 torus, ε = 0.01, {seeds} seeds per point; lines: fits, zero = p*)")
    ax.legend(fontsize=8)
    return fig


def hysteresis_runs(steps: int = 60_000) -> dict:
    from cortexsim.sweeps.protocols import hysteresis, theory_s_star

    s_star = theory_s_star(SIGMA_H)
    crossed = hysteresis([2.5 * s_star, 0.8 * s_star], steps, sigma_h=SIGMA_H, epsilon=0.02, seed=3)
    never = hysteresis([0.8 * s_star, 0.8 * s_star], steps, sigma_h=SIGMA_H, epsilon=0.02, seed=3)
    return {"s_star": s_star, "crossed": crossed, "never": never}


def plot_sheet3d(weights: np.ndarray, s: float, s_star: float):
    """The sheet's grid lines in (x, y, z); an edge that wraps round the periodic
    retina (|dx| or |dy| > L/2) is left out rather than drawn across the box."""
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    from cortexsim.analysis import order_parameters as op

    L = weights.shape[0]
    pts = np.stack([weights[..., 0] % L, weights[..., 1] % L, weights[..., 4]], axis=-1)
    segs = []
    for a, b in ((pts[:, :-1], pts[:, 1:]), (pts[:-1, :], pts[1:, :])):
        a, b = a.reshape(-1, 3), b.reshape(-1, 3)
        ok = (np.abs(a[:, 0] - b[:, 0]) < L / 2) & (np.abs(a[:, 1] - b[:, 1]) < L / 2)
        segs.extend(np.stack([a[ok], b[ok]], axis=1))
    fig = plt.figure(figsize=(8, 6.5))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Line3DCollection(segs, colors="k", linewidths=0.4))
    f = op.folds(weights, periods=(float(L), float(L)))
    rr, cc = np.nonzero(f.det * np.sign(np.median(f.det)) < 0)
    ax.scatter(pts[rr, cc, 0], pts[rr, cc, 1], pts[rr, cc, 2], color="C3", s=8,
               label=f"plaquettes with reversed orientation ({f.count} folds)")
    zmax = float(np.abs(pts[..., 2]).max())
    ax.set_xlim(0, L)
    ax.set_ylim(0, L)
    ax.set_zlim(-zmax, zmax)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z (third feature)")
    ax.set_box_aspect((1, 1, 0.5))
    ax.set_title(f"Sheet grid in feature space above threshold: s = {s / s_star:.1f} s*, σ_h = {SIGMA_H:g}")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, f"{len(QUICK['ratios'])} points x 1 seed x {QUICK['steps']:,} steps "
                                          "per case, short growth and hysteresis runs")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--num-cpus", type=int, default=2)
    ap.add_argument("--growth-only", action="store_true",
                    help="only the linear-stability runs; merged into the existing JSON")
    args = ap.parse_args(argv)
    q = args.quick
    ratios = QUICK["ratios"] if q else RATIOS
    if q:
        args.seeds, args.steps = 1, QUICK["steps"]
    g_seeds, g_ratios, g_steps = (1, QUICK["growth_ratios"], QUICK["growth_steps"]) if q else (4, GROWTH_RATIOS, 40_000)
    config = {"sigma_h": SIGMA_H, "sheet": [32, 32], "steps": args.steps, "seeds": args.seeds,
              "ratios": list(ratios), "growth": {"ratios": list(g_ratios), "seeds": g_seeds, "steps": g_steps,
                                                 "epsilon": 0.01, "amplitude": 0.2, "mode": [2, 3]},
              "presets": {c: v[0] for c, v in CASES.items()}}
    part = {"part_of": NAME, "config": config}
    ls = linear_stability(g_seeds, g_ratios, g_steps) if args.growth_only else None
    if args.growth_only:
        save(plot_growth_rate(ls, g_seeds), f"{NAME}_growth_rate", {**part, "seed": list(range(g_seeds)),
                                                                     "linear_stability": ls}, args.out)
        summary = load(NAME, args.out) or {}
        for k in ("figure", "image", "backend", "versions"):
            summary.pop(k, None)
        summary.update(linear_stability=ls, irreversibility="see fig5_irreversibility.json")
        write_record(NAME, {"config": config, "seed": None, **summary}, args.out)
        return 0
    sweeps = work_dir(__file__, args.out, q)
    results, rows_by_case = {}, {}
    for case in CASES:
        print(f"sweep {case} ...")
        rows = run_case(case, args.seeds, args.steps, args.num_cpus, sweeps, ratios)
        _, path, p_star, name, _ = CASES[case]
        p = np.array([r[path] for r in rows])
        static = static_rms(rows, name)
        ps_amp, slope = fit_amplitude(p, static, p_star)
        ps_lan, beta, gamma = fit_amplitude_landau(p, static, p_star)
        ps_fl, C = fit_fluctuations(p / p_star, np.array([r[f"{name}_mode_power"] for r in rows]), 1.0)
        ps_fl *= p_star
        onset = onset_wavelength(rows, case)
        results[case] = {"p_star_theory": p_star, "p_star_amplitude": ps_lan,
                         "amplitude_fit": {"law": "p^2 = p*^2 + beta A^2 + gamma A^4", "beta": beta,
                                           "gamma": gamma, "window": f"A > {ORDERED_FRACTION} max A, "
                                                                     f"p <= {AMPLITUDE_WINDOW} p*_theory",
                                           "n_points": int(ordered_window(p, static, p_star).sum())},
                         "p_star_sqrt_law": ps_amp, "rel_error_p_star_sqrt_law": ps_amp / p_star - 1,
                         "amplitude_slope": slope,
                         "static_rms": static.tolist(), "p_over_p_star": (p / p_star).tolist(),
                         "p_star_fluctuations": ps_fl, "fluct_C": C, "onset": onset,
                         "wavelength_theory": math.sqrt(2) * math.pi * SIGMA_H,
                         "rel_error_p_star": ps_lan / p_star - 1,
                         "rel_error_wavelength": onset["wavelength"] / (math.sqrt(2) * math.pi * SIGMA_H) - 1}
        rows_by_case[case] = rows
        print(f"  {case}: p* theory {p_star:.3f}, from amplitude {ps_lan:.3f} ({ps_lan / p_star - 1:+.1%}; "
              f"square-root law alone {ps_amp / p_star - 1:+.1%}, beta {beta:+.2f}, gamma {gamma:+.3f}), "
              f"from fluctuations {ps_fl:.3f}; onset wavelength {onset['wavelength']:.2f} "
              f"(theory {math.sqrt(2) * math.pi * SIGMA_H:.2f})")
    h = hysteresis_runs(QUICK["hysteresis_steps"] if q else 60_000)
    ls = linear_stability(g_seeds, g_ratios, g_steps)
    summary = {"sigma_h": SIGMA_H, "sheet": [32, 32], "steps": args.steps, "seeds": args.seeds,
               "cases": {k: {kk: vv for kk, vv in v.items()} for k, v in results.items()},
               "linear_stability": ls, "irreversibility": "see fig5_irreversibility.json"}
    seeds = list(range(args.seeds))     # from the presets' experiment.seed, 0
    save(plot_wavelength(results), f"{NAME}_wavelength", {**part, "seed": seeds}, args.out)
    save(plot_sheet3d(h["crossed"].segment_weights[0], 2.5 * h["s_star"], h["s_star"]), f"{NAME}_sheet3d",
         {**part, "seed": 3}, args.out, bbox_inches="tight")
    save(plot_growth_rate(ls, g_seeds), f"{NAME}_growth_rate", {**part, "seed": list(range(g_seeds))}, args.out)
    save(plot_transition(results, rows_by_case), NAME, {"config": config, "seed": seeds, **summary}, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
