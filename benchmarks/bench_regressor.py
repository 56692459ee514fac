"""NeuralGasRegressor training throughput: the Taichi kernel vs numpy running the same rule.

Both engines run the rule of :mod:`cortexsim.kernels.local_linear` (rank the
units, correct outputs and Jacobians with the soft-max rank weights, move the
prototypes by the neural gas step; Martinetz, Berkovich & Schulten 1993) on the
Mackey-Glass benchmark inputs (x(t), x(t-6), x(t-12), x(t-18) -> x(t+85)), in
the same run.  The numpy engine (:func:`cortexsim.models.local_maps.local_map_step`,
vectorised over units, a Python loop over steps) runs fewer steps; both rates are
steps per second of training after the first (compiling) call, the Taichi one the
best of ``--repeats`` runs.  Also the NRMSE of both on held-out data after the same
short run: the same rule should give the same error.

    PYTHONPATH=. python benchmarks/bench_regressor.py [--quick] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cortexsim import NeuralGasRegressor
from cortexsim.datasets import delay_embed, mackey_glass


def timed_fit(model: NeuralGasRegressor, x: np.ndarray, y: np.ndarray) -> float:
    t0 = time.perf_counter()
    model.fit(x, y)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 50 only, few steps")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    series = mackey_glass(6000 + 103, seed=0)
    test = mackey_glass(2000 + 103, seed=1000)
    x, y = delay_embed(series)
    xt, yt = delay_embed(test)
    scale = float(np.std(series))
    cases = [(50, 2_000, 200)] if args.quick else [(100, 200_000, 5_000), (1000, 200_000, 2_000)]
    print("NeuralGasRegressor training, Mackey-Glass inputs (D = 4, M = 1), arch cpu")
    print(f"{'N':>6s} {'engine':>7s} {'steps':>8s} {'time s':>8s} {'steps/s':>10s} {'NRMSE (same steps)':>19s}")
    ratios = []
    for n_units, steps, numpy_steps in cases:
        kw = dict(n_units=n_units, random_state=0)
        NeuralGasRegressor(n_steps=10, arch="cpu", **kw).fit(x, y)  # compile
        t_ti = min(timed_fit(NeuralGasRegressor(n_steps=steps, arch="cpu", **kw), x, y) for _ in range(args.repeats))
        t_np = timed_fit(ref := NeuralGasRegressor(n_steps=numpy_steps, engine="numpy", **kw), x, y)
        same = NeuralGasRegressor(n_steps=numpy_steps, arch="cpu", **kw).fit(x, y)
        e_np = np.sqrt(np.mean((ref.predict(xt) - yt) ** 2)) / scale
        e_ti = np.sqrt(np.mean((same.predict(xt) - yt) ** 2)) / scale
        r_ti, r_np = steps / t_ti, numpy_steps / t_np
        ratios.append((n_units, r_ti / r_np))
        print(f"{n_units:6d} {'taichi':>7s} {steps:8d} {t_ti:8.2f} {r_ti:10.0f} {e_ti:19.4f}")
        print(f"{n_units:6d} {'numpy':>7s} {numpy_steps:8d} {t_np:8.2f} {r_np:10.0f} {e_np:19.4f}")
    for n_units, ratio in ratios:
        print(f"N = {n_units}: Taichi / numpy throughput {ratio:.1f}x (goal >= 10x: {'met' if ratio >= 10 else 'NOT met'})")


if __name__ == "__main__":
    main()
