"""Online elastic-net throughput on a 128 x 128 sheet: cortexsim's modes against numpy, one run.

Work: a planar sheet of H x W units learns 2-D uniform inputs with the
elastic-net step of :mod:`cortexsim.kernels.elastic_net` (soft assignment of
the stimulus to every unit, then the assignment pull and the tension of the
4-neighbour Laplacian for every unit), K from 0.2 to 0.02, alpha from 0.5 to
0.05, beta = 0.2.  The peer is the same step written in numpy (vectorised over
the units, one stimulus at a time), float32.

    python benchmarks/bench_elastic_net.py              # 128 x 128
    python benchmarks/bench_elastic_net.py --quick      # fewer steps
    python benchmarks/bench_elastic_net.py --shape 64x64 --repeat 3

Each implementation runs in its own subprocess, after a warm-up (compilation)
outside the timing; ``--repeat`` runs the whole set again and prints every
number, because a shared machine makes single numbers noisy.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from bench_worker import run_worker  # the sibling module: benchmarks run as scripts

SCHEDULE = dict(k_width=(0.2, 0.02), alpha=(0.5, 0.05), beta=0.2)
MODES = ("serial", "parallel", "dual")


def _data(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((n, 2)).astype(np.float32)


def numpy_steps(w: np.ndarray, x: np.ndarray, k: np.ndarray, a: np.ndarray, beta: float, h: int, wd: int) -> None:
    """The kernel's step on a plane (no periodic inputs), one stimulus at a time, in place."""
    grid = w.reshape(h, wd, -1)
    for t in range(x.shape[0]):
        d = ((x[t] - w) ** 2).sum(1)
        p = np.exp((d - d.min()) * (-0.5 / (k[t] * k[t])))
        p /= p.sum()
        lap = np.zeros_like(grid)
        lap[1:] += grid[:-1] - grid[1:]
        lap[:-1] += grid[1:] - grid[:-1]
        lap[:, 1:] += grid[:, :-1] - grid[:, 1:]
        lap[:, :-1] += grid[:, 1:] - grid[:, :-1]
        w += a[t] * (p[:, None] * (x[t] - w) + beta * k[t] * lap.reshape(w.shape))


def worker(impl: str, h: int, wd: int, steps: int) -> dict:
    x = _data(steps)
    out: dict = {"impl": impl, "steps": steps}
    if impl == "numpy":
        t = np.arange(steps) / steps
        (k0, k1), (a0, a1) = SCHEDULE["k_width"], SCHEDULE["alpha"]
        k = (k0 * (k1 / k0) ** t).astype(np.float32)
        a = (a0 * (a1 / a0) ** t).astype(np.float32)
        w = np.random.default_rng(1).random((h * wd, 2)).astype(np.float32)
        numpy_steps(w.copy(), x[:4], k, a, SCHEDULE["beta"], h, wd)
        t0 = time.perf_counter()
        numpy_steps(w, x, k, a, SCHEDULE["beta"], h, wd)
        dt = time.perf_counter() - t0
    else:
        import cortexsim

        mode = impl.split(":")[1]
        kw = dict(shape=(h, wd), topology="plane", n_steps=steps, random_state=0, arch="cpu",
                  kernel_mode=mode, **SCHEDULE)
        cortexsim.ElasticNet(**kw).partial_fit(x[:8])  # compile outside the timing
        net = cortexsim.ElasticNet(**kw)
        t0 = time.perf_counter()
        net.partial_fit(x)
        _ = net.weights_
        dt = time.perf_counter() - t0
    out["rate"] = steps / dt
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", nargs=4, metavar=("IMPL", "H", "W", "STEPS"), help=argparse.SUPPRESS)
    ap.add_argument("--shape", default="128x128")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--quick", action="store_true", help="a tenth of the steps")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=900.0)
    args = ap.parse_args()
    if args.worker:
        impl, h, wd, steps = args.worker
        print(json.dumps(worker(impl, int(h), int(wd), int(steps))))
        return
    h, wd = (int(v) for v in args.shape.lower().split("x"))
    steps = max(args.steps // (10 if args.quick else 1), 10)
    impls = [f"cortexsim:{m}" for m in MODES] + ["numpy"]
    rates: dict[str, list] = {i: [] for i in impls}
    for _ in range(args.repeat):
        for impl in impls:
            res = run_worker(__file__, impl, h, wd, steps, args.timeout)
            rates[impl].append(res.get("rate", res.get("error")))
            print(f"  measured {impl}: " + (f"{res['rate']:,.1f} steps/s" if "rate" in res else res["error"]),
                  flush=True)
    peer = [r for r in rates["numpy"] if isinstance(r, float)]
    best = max(peer) if peer else None
    print(f"\nelastic net, {h}x{wd} plane, 2-D inputs, {steps:,} steps per run")
    print(f"{'implementation':<20} {'steps/s (each run)':<36} {'best x numpy':>12}")
    for impl, rs in rates.items():
        nums = [r for r in rs if isinstance(r, float)]
        shown = ", ".join(f"{r:,.0f}" if isinstance(r, float) else str(r) for r in rs)
        vs = f"{max(nums) / best:.1f}" if nums and best else "-"
        print(f"{impl:<20} {shown:<36} {vs:>12}")


if __name__ == "__main__":
    main()
