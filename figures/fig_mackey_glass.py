"""Mackey-Glass prediction, 85 steps ahead: neural gas + local linear maps against its peers.

Martinetz, Berkovich & Schulten (1993) predicted the Mackey-Glass series (tau =
17) from the delay coordinates x(t), x(t - 6), x(t - 12), x(t - 18) to
x(t + 85) with a neural gas and local linear maps, and reported results that
"compare very favorably" with back-propagation and radial basis function
networks.  This script measures, in one run and on the same data, the
normalised RMS error (RMS error / standard deviation of the series) on a
held-out trajectory (another initial history) for

* neural gas + local linear maps (:class:`cortexsim.NeuralGasRegressor`), also with the
  final weighted least-squares refinement (``refine=True``),
* k-means + local linear maps and SOM + local linear maps (the same output rule on
  prototypes placed by k-means or a Kohonen sheet),
* scikit-learn's ``MLPRegressor`` (back-propagation, Adam, one hidden layer of N ReLU units, on
  standardised inputs, a fixed number of epochs),
* an RBF network (Moody & Darken 1989): k-means centres, Gaussian basis of width the
  RMS distance to the 2 nearest centres, linear least-squares read-out,

against the number of units N (training set fixed) and against the training-set
size (N fixed), and draws an iterated (free-running) prediction: a model of
x(t + 6) fed its own outputs.

Usage::

    python figures/fig_mackey_glass.py [--seed 0] [--quick] [--out DIR]
    python figures/fig_mackey_glass.py --replot      # redraw from <out>/fig_mackey_glass.json
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from cortexsim.viz.figure_output import figure_name, figure_parser, load, save

NAME = figure_name(__file__)
FULL = {"units": [25, 50, 100, 200, 500, 1000], "units_train": 10_000, "train_sizes": [500, 1000, 2000, 5000, 10_000],
        "sizes_units": 200, "n_test": 3000, "ng_steps": 200_000, "mlp_max_iter": 200, "free_units": 500,
        "free_iterations": 60}
QUICK = {"units": [10, 20], "units_train": 600, "train_sizes": [300, 600], "sizes_units": 10, "n_test": 300,
         "ng_steps": 4000, "mlp_max_iter": 30, "free_units": 20, "free_iterations": 10}
DIM, LAG, HORIZON = 4, 6, 85
METHODS = ("ng", "ng_refined", "kmeans", "som", "mlp", "rbf")
LABELS = {"ng": "neural gas + LLM", "ng_refined": "neural gas + LLM + WLS", "kmeans": "k-means + LLM",
          "som": "SOM + LLM", "mlp": "MLP (back-propagation)", "rbf": "RBF network (Moody & Darken)"}
COLOURS = {"ng": "C3", "ng_refined": "C1", "kmeans": "C0", "som": "C2", "mlp": "C4", "rbf": "C7"}


class RBFNetwork:
    """Gaussian radial basis functions on k-means centres, linear least-squares read-out (Moody & Darken 1989):
    y(x) = b + sum_j c_j exp(-|x - m_j|^2 / (2 sigma_j^2)), sigma_j the RMS distance of m_j to its
    ``p`` nearest centres."""

    def __init__(self, n_units: int, seed: int, p: int = 2, ridge: float = 1e-8):
        self.n_units, self.seed, self.p, self.ridge = n_units, seed, p, ridge

    def _design(self, x: np.ndarray) -> np.ndarray:
        d2 = np.sum(x ** 2, 1)[:, None] - 2 * x @ self.centres.T + np.sum(self.centres ** 2, 1)[None, :]
        return np.concatenate([np.ones((x.shape[0], 1)), np.exp(-np.maximum(d2, 0) / (2 * self.sigma ** 2))], 1)

    def fit(self, x: np.ndarray, y: np.ndarray) -> "RBFNetwork":
        from sklearn.cluster import KMeans

        self.centres = KMeans(self.n_units, n_init=1, random_state=self.seed).fit(x).cluster_centers_
        cc = np.sum((self.centres[:, None] - self.centres[None]) ** 2, -1)
        np.fill_diagonal(cc, np.inf)
        p = min(self.p, self.n_units - 1) if self.n_units > 1 else 0
        self.sigma = np.sqrt(np.mean(np.sort(cc, 1)[:, :p], 1)) if p else np.ones(1)
        phi = self._design(x)
        a = phi.T @ phi
        a[np.diag_indices_from(a)] += self.ridge * np.trace(a) / a.shape[0]
        self.coef = np.linalg.solve(a, phi.T @ y)
        return self

    def predict(self, x: np.ndarray) -> np.ndarray:
        return self._design(x) @ self.coef


def make_model(method: str, n_units: int, cfg: dict, seed: int):
    from sklearn.neural_network import MLPRegressor
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    from cortexsim import NeuralGasRegressor

    if method == "mlp":
        # standardised inputs: on the raw ones (0.4 ... 1.3) Adam stalled at the linear fit (NRMSE 0.55)
        return make_pipeline(StandardScaler(), MLPRegressor(
            hidden_layer_sizes=(n_units,), max_iter=cfg["mlp_max_iter"], batch_size=256, tol=1e-7,
            n_iter_no_change=30, random_state=seed))
    if method == "rbf":
        return RBFNetwork(n_units, seed)
    partition = {"ng": "neural_gas", "ng_refined": "neural_gas"}.get(method, method)
    return NeuralGasRegressor(n_units=n_units, partition=partition, n_steps=cfg["ng_steps"],
                              refine=method == "ng_refined", random_state=seed, arch="cpu")


def nrmse(pred: np.ndarray, y: np.ndarray, scale: float) -> float:
    return float(np.sqrt(np.mean((np.ravel(pred) - np.ravel(y)) ** 2)) / scale)


def sweep(values: list[int], fit_one: Callable[[str, int], tuple[float, float]]) -> dict[str, Any]:
    out: dict[str, Any] = {m: {"nrmse": [], "fit_s": []} for m in METHODS}
    for v in values:
        for m in METHODS:
            e, s = fit_one(m, v)
            out[m]["nrmse"].append(e)
            out[m]["fit_s"].append(s)
            print(f"  {m:11s} {v:6d}: NRMSE {e:.4f} ({s:.1f} s)", flush=True)
    return out


def iterate(model, start: np.ndarray, n_iter: int) -> np.ndarray:
    """Free-running prediction: the state (x(t), x(t-6), x(t-12), x(t-18)) -> x(t+6), fed back n_iter times.
    ``start`` (n, 4) states; returns (n, n_iter) predictions of x(t + 6 k), k = 1 ... n_iter."""
    state = np.array(start, np.float64)
    out = np.empty((state.shape[0], n_iter))
    for k in range(n_iter):
        nxt = np.ravel(model.predict(state))
        out[:, k] = nxt
        state = np.concatenate([nxt[:, None], state[:, :-1]], axis=1)
    return out


def draw(res: dict[str, Any], cfg: dict):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    ax = axes[0, 0]
    for m in METHODS:
        ax.loglog(cfg["units"], res["vs_units"][m]["nrmse"], "o-", color=COLOURS[m], label=LABELS[m])
    ax.set(xlabel="number of units N", ylabel="normalised RMS error, 85 steps ahead",
           title=f"(a) against N ({cfg['units_train']:,} training rows)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[0, 1]
    for m in METHODS:
        ax.loglog(cfg["train_sizes"], res["vs_train"][m]["nrmse"], "o-", color=COLOURS[m], label=LABELS[m])
    ax.set(xlabel="training rows", ylabel="normalised RMS error, 85 steps ahead",
           title=f"(b) against the training set (N = {cfg['sizes_units']})")
    ax.grid(True, which="both", alpha=0.3)
    fr = res["free_running"]
    ax = axes[1, 0]
    t = np.asarray(fr["t"])
    ax.plot(t, fr["true"], "k-", lw=1.5, label="Mackey-Glass (held out)")
    for m in ("ng", "mlp"):
        ax.plot(t[1:], fr["trajectory"][m], ".-", color=COLOURS[m], ms=3, lw=0.8, label=f"{LABELS[m]}, iterated")
    ax.set(xlabel="t (time units from the start)", ylabel="x(t)",
           title=f"(c) free-running prediction, steps of 6 (N = {cfg['free_units']})")
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[1, 1]
    steps = np.asarray(fr["steps_ahead"])
    for m in ("ng", "kmeans", "mlp", "rbf"):
        ax.semilogy(steps, fr["nrmse_vs_steps"][m], "o-", ms=3, color=COLOURS[m], label=f"{LABELS[m]}, iterated")
    for m in ("ng", "mlp"):
        direct = res["vs_units"][m]["nrmse"][cfg["units"].index(cfg["free_units"])] \
            if cfg["free_units"] in cfg["units"] else None
        if direct is not None:
            ax.plot([HORIZON], [direct], "*", ms=12, color=COLOURS[m], label=f"{LABELS[m]}, direct 85 steps")
    ax.set(xlabel="steps ahead", ylabel="normalised RMS error",
           title="(d) iterated prediction error on the held-out trajectory")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Mackey-Glass (tau = 17), inputs x(t), x(t-6), x(t-12), x(t-18): "
                 "neural gas + local linear maps vs peers (Martinetz, Berkovich & Schulten 1993)")
    fig.tight_layout()
    return fig


def summary(res: dict[str, Any], cfg: dict) -> list[str]:
    """Plain statements of where the neural gas wins and where not, from the measured numbers."""
    notes = []
    # the 1993 claim: neural gas + local linear maps against back-propagation and RBF networks
    for key, axis_name, values in (("vs_units", "N", cfg["units"]), ("vs_train", "training rows", cfg["train_sizes"])):
        ng = np.asarray(res[key]["ng"]["nrmse"])
        for peer in ("mlp", "rbf"):
            pe = np.asarray(res[key][peer]["nrmse"])
            won = [v for v, a, b in zip(values, ng, pe) if a < b]
            lost = [v for v, a, b in zip(values, ng, pe) if a >= b]
            notes.append(f"1993 claim, against {axis_name}: neural gas + LLM beats {LABELS[peer]} at {axis_name} = "
                         f"{won or 'none'}; not at {lost or 'none'}")
    notes.append(f"caveats: one seed; the MLP trains for a fixed {cfg['mlp_max_iter']} epochs (Adam, standardised "
                 "inputs) and more epochs would lower its error (not measured here); the local-map methods share "
                 "one output rule, so their differences come from the partition alone")
    for key, axis_name, values in (("vs_units", "N", cfg["units"]), ("vs_train", "training rows", cfg["train_sizes"])):
        for i, v in enumerate(values):
            errs = {m: res[key][m]["nrmse"][i] for m in METHODS}
            best = min(errs, key=errs.get)
            others = {m: e for m, e in errs.items() if m not in ("ng", "ng_refined")}
            peer = min(others, key=others.get)
            verdict = "wins" if errs["ng"] < others[peer] else "does not win"
            notes.append(f"{axis_name} = {v}: neural gas + LLM {errs['ng']:.4f} {verdict} against the best "
                         f"other method ({LABELS[peer]} {others[peer]:.4f}); best of all: {LABELS[best]} "
                         f"{errs[best]:.4f}")
    return notes


def quiet_convergence_warnings() -> None:
    """The MLP runs a fixed number of epochs (recorded in the JSON); its 'not converged' warning
    would repeat for every fit."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning

    warnings.simplefilter("ignore", ConvergenceWarning)


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "N = 10, 20; 300-600 training rows; 4,000 online steps")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--replot", action="store_true", help="redraw the picture and notes from the kept JSON record")
    args = ap.parse_args(argv)
    if args.replot:
        rec = load(NAME, args.out)
        if rec is None:
            raise SystemExit(f"--replot: no {NAME}.json in {args.out}; run without --replot first")
        notes = summary(rec["results"], rec["config"])
        meta = {k: rec[k] for k in ("config", "seed", "results", "elapsed_s")}
        save(draw(rec["results"], rec["config"]), NAME, {**meta, "notes": notes, "arch": rec["backend"]["arch"]},
             args.out)
        print("\n".join(notes))
        return 0
    cfg = dict(QUICK if args.quick else FULL)
    quiet_convergence_warnings()
    from cortexsim.datasets import delay_embed, mackey_glass

    start = time.perf_counter()
    n_train_max = max(cfg["units_train"], max(cfg["train_sizes"]))
    lead = (DIM - 1) * LAG + HORIZON
    train_series = mackey_glass(n_train_max + lead, seed=args.seed)
    test_series = mackey_glass(cfg["n_test"] + lead, seed=args.seed + 1000)  # another initial history
    scale = float(np.std(np.concatenate([train_series, test_series])))
    x_all, y_all = delay_embed(train_series, DIM, LAG, HORIZON)
    x_test, y_test = delay_embed(test_series, DIM, LAG, HORIZON)

    def fit_one(method: str, n_units: int, n_train: int) -> tuple[float, float]:
        t0 = time.perf_counter()
        model = make_model(method, n_units, cfg, args.seed).fit(x_all[:n_train], y_all[:n_train])
        return nrmse(model.predict(x_test), y_test, scale), time.perf_counter() - t0

    print("against the number of units", flush=True)
    res: dict[str, Any] = {"vs_units": sweep(cfg["units"], lambda m, n: fit_one(m, n, cfg["units_train"]))}
    print("against the training-set size", flush=True)
    res["vs_train"] = sweep(cfg["train_sizes"], lambda m, n: fit_one(m, cfg["sizes_units"], n))

    # free-running: one-step (6 time units) models, fed back
    print("free-running prediction", flush=True)
    x6, y6 = delay_embed(train_series, DIM, LAG, LAG)
    xt6, _, t6 = delay_embed(test_series, DIM, LAG, LAG, return_times=True)
    n_it = cfg["free_iterations"]
    fr: dict[str, Any] = {"steps_ahead": [LAG * (k + 1) for k in range(n_it)], "nrmse_vs_steps": {}, "trajectory": {}}
    t_first = t6[0]
    usable = t6 + LAG * n_it < test_series.shape[0]
    starts = np.nonzero(usable)[0]
    truth = np.stack([test_series[t6[starts] + LAG * (k + 1)] for k in range(n_it)], axis=1)
    for m in ("ng", "kmeans", "mlp", "rbf"):
        model = make_model(m, cfg["free_units"], cfg, args.seed).fit(x6[:cfg["units_train"]], y6[:cfg["units_train"]])
        pred = iterate(model, xt6[starts], n_it)
        fr["nrmse_vs_steps"][m] = [nrmse(pred[:, k], truth[:, k], scale) for k in range(n_it)]
        if m in ("ng", "mlp"):
            fr["trajectory"][m] = pred[0].tolist()
        print(f"  {m:11s}: NRMSE after {LAG * n_it} steps {fr['nrmse_vs_steps'][m][-1]:.4f}", flush=True)
    fr["t"] = [LAG * k for k in range(n_it + 1)]
    fr["true"] = test_series[t_first + LAG * np.arange(n_it + 1)].tolist()
    res["free_running"] = fr

    notes = summary(res, cfg)
    for line in notes:
        print(line)
    elapsed = time.perf_counter() - start
    meta = {"config": {**cfg, "dim": DIM, "lag": LAG, "horizon": HORIZON, "tau": 17,
                       "train_series": "mackey_glass(seed=seed)", "test_series": "mackey_glass(seed=seed + 1000)",
                       "nrmse_scale": "std of train and test series together", "quick": args.quick,
                       "methods": LABELS},
            "seed": args.seed, "arch": "cpu", "results": res, "notes": notes, "elapsed_s": round(elapsed, 1)}
    save(draw(res, cfg), NAME, meta, args.out)
    print(f"wrote {args.out / (NAME + '.png')} in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
