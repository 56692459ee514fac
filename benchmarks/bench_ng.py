"""Neural gas: Taichi kernel vs a vectorised numpy neural gas vs scikit-learn.

1. N = 1,000 units on 3-D clustered data, 50,000 online steps, the same
   stimuli for the Taichi and numpy runs (so the distortions must agree);
   MiniBatchKMeans with 1,000 clusters on the same data.
2. N = 100,000 units, 50,000 steps with Taichi; the numpy reference runs a
   shorter stretch and its time per step is reported (MiniBatchKMeans with
   as many clusters as a sizeable part of the data is not meaningful: n/a).
3. The kind of data of Martinetz et al. (1993): 15 separate clusters, 60
   units; quantisation error of neural gas (online, batch, and online followed
   by Lloyd iterations) vs k-means (random and k-means++ initialisation, and
   MiniBatchKMeans).

    PYTHONPATH=. python benchmarks/bench_ng.py [--quick] [--dual] [--schedules]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cortexsim.models.neural_gas import NeuralGas
from cortexsim.kernels.neural_gas import ranks_needed


def clustered(n: int, dim: int, n_clusters: int, seed: int, width: float = 1.0, spread: float = 12.0):
    rng = np.random.default_rng(seed)
    centres = rng.random((n_clusters, dim)) * spread
    return (centres[rng.integers(0, n_clusters, n)] + width * rng.random((n, dim))).astype(np.float32)


def numpy_neural_gas(w0: np.ndarray, x: np.ndarray, lam: np.ndarray, eps: np.ndarray, tol: float) -> np.ndarray:
    """The reference: per step, distances, argpartition of the K nearest, their
    stable order, and Delta w = eps exp(-k/lambda) (v - w) for k < K (float32)."""
    w = w0.copy()
    n = w.shape[0]
    K = ranks_needed(lam, tol, n)
    for t in range(x.shape[0]):
        v = x[t]
        d = np.einsum("ij,ij->i", w - v, w - v)
        k = K[t]
        near = np.argpartition(d, k - 1)[:k] if k < n else np.arange(n)
        near = near[np.argsort(d[near], kind="stable")]
        h = (eps[t] * np.exp(-np.arange(k) / lam[t])).astype(np.float32)
        w[near] += h[:, None] * (v - w[near])
    return w


def distortion(w: np.ndarray, x: np.ndarray) -> float:
    from cortexsim.kernels.bmu import find_bmus

    return float(np.mean(find_bmus(w, x)[2].astype(np.float64)))


def stream_of(model: NeuralGas, data: np.ndarray, n_steps: int) -> np.ndarray:
    """The stimuli the model's block-seeded stream presents (so numpy sees the same)."""
    from cortexsim.features.base import ArraySource
    from cortexsim.models.online import BLOCK_STEPS

    src = ArraySource(data)
    blocks = [model.block_stimuli(src, b) for b in range((n_steps + BLOCK_STEPS - 1) // BLOCK_STEPS)]
    return np.concatenate(blocks)[:n_steps]


def run_case(n_units: int, n_steps: int, data: np.ndarray, test: np.ndarray, numpy_steps: int,
             kmeans: bool, rows: list, repeats: int = 3, modes: tuple[str, ...] = ("auto",)) -> None:
    from sklearn.cluster import MiniBatchKMeans

    for mode in modes:
        kw = dict(n_units=n_units, n_steps=n_steps, random_state=0, init="samples", kernel_mode=mode)
        warm = NeuralGas(**{**kw, "n_steps": 10}).fit(data)  # compile outside the timing
        t_ti = float("inf")
        for _ in range(repeats):  # best of `repeats`, as timeit does: the least disturbed run
            t = time.perf_counter()
            ng = NeuralGas(**kw).fit(data)
            t_ti = min(t_ti, time.perf_counter() - t)
        d_ti = distortion(ng.cluster_centers_, test)
        rows.append((f"taichi NG ({ng.kernel_mode_})", n_units, n_steps, t_ti, t_ti / n_steps * 1e6, d_ti))
    kw.pop("kernel_mode")

    ref = NeuralGas(**kw)
    ref.initialize(__import__("cortexsim.features.base", fromlist=["ArraySource"]).ArraySource(data))
    w0 = ref.cluster_centers_
    x = stream_of(ref, data, numpy_steps)
    lam = ref.lam_schedule_.values(0, numpy_steps).astype(np.float64)
    eps = ref.epsilon_schedule_.values(0, numpy_steps).astype(np.float64)
    t_np = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        w_np = numpy_neural_gas(w0, x, lam, eps, ref.tol)
        t_np = min(t_np, time.perf_counter() - t)
    d_np = distortion(w_np, test) if numpy_steps == n_steps else float("nan")
    rows.append(("numpy NG", n_units, numpy_steps, t_np, t_np / numpy_steps * 1e6, d_np))
    if kmeans:
        t = time.perf_counter()
        km = MiniBatchKMeans(n_units, batch_size=4096, n_init=1, random_state=0).fit(data)
        t_km = time.perf_counter() - t
        rows.append(("sklearn MiniBatchKMeans", n_units, f"{km.n_iter_} it", t_km, float("nan"),
                     distortion(km.cluster_centers_.astype(np.float32), test)))
    del warm


def print_rows(title: str, rows: list) -> None:
    print(f"\n{title}")
    print(f"{'method':28s} {'N':>7s} {'steps':>8s} {'time s':>8s} {'us/step':>9s} {'distortion':>11s}")
    for name, n, steps, secs, per, dist in rows:
        print(f"{name:28s} {n:7d} {str(steps):>8s} {secs:8.2f} {per:9.1f} {dist:11.5f}")


def main() -> None:
    from cortexsim import backend

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps (smoke run)")
    ap.add_argument("--repeats", type=int, default=3, help="time the best of this many runs (default 3)")
    ap.add_argument("--dual", action="store_true",
                    help="time the neural gas on two threads too (kernel_mode='dual'; the same result bit for bit)")
    ap.add_argument("--schedules", action="store_true",
                    help="also neural gas with other annealing schedules (+ Lloyd) on the 1993 data")
    args = ap.parse_args()
    arch = backend.ensure_init()
    print(f"arch: {arch}; times are the best of {args.repeats} runs at N = 1,000")
    steps = 5_000 if args.quick else 50_000

    data = clustered(200_000, 3, 15, seed=1)
    test = clustered(50_000, 3, 15, seed=1)[::-1].copy()
    modes = ("serial", "dual") if args.dual else ("auto",)
    rows: list = []
    run_case(1_000, steps, data, test, steps, True, rows, args.repeats, modes)
    print_rows("N = 1,000 units, 3-D clustered data", rows)
    ti_row, np_row = rows[0], rows[len(modes)]
    print(f"speed-up over numpy: {np_row[3] / ti_row[3]:.1f}x; distortion ratio taichi/numpy "
          f"{ti_row[5] / np_row[5]:.4f}")
    if args.dual:
        print(f"two threads against one: {rows[0][3] / rows[1][3]:.2f}x")

    rows = []
    run_case(100_000, steps, data, test, 1_000 if not args.quick else 200, False, rows, 1, modes)
    print_rows("N = 100,000 units (numpy: time per step over a shorter run)", rows)
    print(f"speed-up per step over numpy: {rows[len(modes)][4] / rows[0][4]:.1f}x")
    if args.dual:
        print(f"two threads against one: {rows[0][3] / rows[1][3]:.2f}x")

    from sklearn.cluster import KMeans, MiniBatchKMeans

    rows93 = []
    x2 = clustered(20_000, 2, 15, seed=3, width=1.0, spread=20.0)
    t2 = clustered(20_000, 2, 15, seed=3, width=1.0, spread=20.0)[::-1].copy()
    qe = {}
    for seed in range(5):
        for steps in (20_000, 200_000):
            ng = NeuralGas(60, n_steps=steps, random_state=seed, init="samples").fit(x2)
            qe.setdefault(f"neural gas ({steps // 1000}k steps)", []).append(distortion(ng.cluster_centers_, t2))
            # Lloyd iterations from the neural-gas units: the local minimum of the basin
            # neural gas found (lambda -> 0 is k-means), to compare basins with k-means++
            km = KMeans(60, init=ng.cluster_centers_.astype(np.float64), n_init=1).fit(x2)
            qe.setdefault(f"neural gas ({steps // 1000}k) + Lloyd", []).append(
                distortion(km.cluster_centers_.astype(np.float32), t2))
        ng = NeuralGas(60, algorithm="batch", random_state=seed, init="samples").fit(x2)
        qe.setdefault("batch neural gas (30 epochs)", []).append(distortion(ng.cluster_centers_, t2))
        km = KMeans(60, init="random", n_init=1, random_state=seed).fit(x2)
        qe.setdefault("k-means, random init", []).append(distortion(km.cluster_centers_.astype(np.float32), t2))
        km = KMeans(60, init="k-means++", n_init=1, random_state=seed).fit(x2)
        qe.setdefault("k-means++", []).append(distortion(km.cluster_centers_.astype(np.float32), t2))
        km = KMeans(60, init="k-means++", n_init=10, random_state=seed).fit(x2)
        qe.setdefault("k-means++ (10 restarts)", []).append(distortion(km.cluster_centers_.astype(np.float32), t2))
        if args.schedules:
            # Does a slower or wider annealing find a better basin than k-means++?
            for lam0 in (10.0, 30.0):
                for steps in (200_000, 1_000_000):
                    for eps_f in (0.005, 0.0005):
                        ng = NeuralGas(60, n_steps=steps, lam=(lam0, 0.01), epsilon=(0.5, eps_f),
                                       random_state=seed, init="samples").fit(x2)
                        km = KMeans(60, init=ng.cluster_centers_.astype(np.float64), n_init=1).fit(x2)
                        qe.setdefault(f"NG lam {lam0:g}, {steps // 1000}k, eps_f {eps_f:g} + Lloyd", []).append(
                            distortion(km.cluster_centers_.astype(np.float32), t2))
        mb = MiniBatchKMeans(60, n_init=1, random_state=seed).fit(x2)
        qe.setdefault("MiniBatchKMeans", []).append(distortion(mb.cluster_centers_.astype(np.float32), t2))
    print("\n15 separate clusters in 2-D, 60 units (Martinetz et al. 1993's setting), 5 seeds")
    print(f"{'method':44s} {'mean distortion':>16s} {'worst':>9s}")
    for name, v in qe.items():
        print(f"{name:44s} {np.mean(v):16.5f} {np.max(v):9.5f}")
    del rows93


if __name__ == "__main__":
    main()
