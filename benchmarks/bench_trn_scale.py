"""Topology representing network at scale: the competitive Hebbian rule on
adjacency slots (memory linear in N) against the dense (N, N) age matrix, and
against the neural gas alone (the graph's cost), in the same run.

For each N: a TRN (Martinetz & Schulten 1994) on uniform 3-D data, its
default schedules over ``40 N`` steps, of which the first ``--steps`` are timed
after a short warm-up (the compile); steps/s, the graph's bytes per unit
(``graph_nbytes_ / N``), its slots, edges and largest degree, and the
process's peak RSS.  The dense storage runs where its 4 N^2 bytes fit
(N <= 8192, the model's limit), the neural gas without CHL everywhere.

    PYTHONPATH=. python benchmarks/bench_trn_scale.py [--quick] [--sizes 1000 10000 100000]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from cortexsim.features.base import ArraySource
from cortexsim.models.neural_gas import NeuralGas
from cortexsim.models.trn import MAX_DENSE_UNITS, TopologyRepresentingNetwork

GIB = 2 ** 30


def peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # kB on Linux


def time_model(model, source: ArraySource, warmup: int, steps: int) -> float:
    """Steps per second over ``steps`` steps after ``warmup`` (which compiles)."""
    model.initialize(source)
    model.train_steps(source, warmup)
    t = time.perf_counter()
    model.train_steps(source, steps)
    return steps / (time.perf_counter() - t)


def run_size(n: int, steps: int, warmup: int, seed: int) -> list[dict]:
    data = np.random.default_rng(seed).random((max(4 * n, 20_000), 3)).astype(np.float32)
    src = ArraySource(data)
    kw = dict(n_units=n, n_steps=40 * n, random_state=seed, chunk_size=8192)
    rows = []
    trn = TopologyRepresentingNetwork(edge_storage="adjacency", **kw)
    rate = time_model(trn, src, warmup, steps)
    edges = trn.edges_
    deg = np.bincount(edges.ravel(), minlength=n)
    rows.append({"model": "TRN, adjacency slots", "n_units": n, "steps_per_s": rate,
                 "graph_bytes_per_unit": trn.graph_nbytes_ / n, "slots": trn._graph.slots,
                 "edges": int(len(edges)), "max_degree": int(deg.max()), "peak_rss_gib": peak_rss_bytes() / GIB})
    if n <= MAX_DENSE_UNITS:
        dense = TopologyRepresentingNetwork(edge_storage="dense", **kw)
        rate_d = time_model(dense, src, warmup, steps)
        same = bool(np.array_equal(dense.edges_, edges) and np.array_equal(dense.edge_ages_, trn.edge_ages_))
        rows.append({"model": "TRN, dense matrix", "n_units": n, "steps_per_s": rate_d,
                     "graph_bytes_per_unit": dense.graph_nbytes_ / n, "edges": int(len(dense.edges_)),
                     "same_graph": same, "peak_rss_gib": peak_rss_bytes() / GIB})
    ng = NeuralGas(**kw)
    rows.append({"model": "neural gas, no graph", "n_units": n, "steps_per_s": time_model(ng, src, warmup, steps),
                 "peak_rss_gib": peak_rss_bytes() / GIB})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, few steps (smoke run)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 8192, 100_000])
    ap.add_argument("--steps", type=int, default=20_000, help="timed steps per model (default 20,000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the rows to this JSON file")
    args = ap.parse_args()
    sizes, steps, warmup = (([300, 2000], 2000, 500) if args.quick else (args.sizes, args.steps, 2000))
    from cortexsim.backend import current_arch, ensure_init

    ensure_init("cpu")
    rows = []
    print(f"TRN at scale, arch {current_arch()}, {steps} timed steps per model (the first of 40 N; lambda ~ 10)")
    print(f"{'model':24s} {'N':>8s} {'steps/s':>9s} {'vs slots':>9s} {'graph B/unit':>13s} "
          f"{'slots':>6s} {'edges':>8s} {'max deg':>8s} {'peak RSS GiB':>13s}")
    for n in sizes:
        size_rows = run_size(n, steps, warmup, args.seed)
        base = size_rows[0]["steps_per_s"]
        for r in size_rows:
            print(f"{r['model']:24s} {n:8d} {r['steps_per_s']:9.0f} {r['steps_per_s'] / base:8.2f}x "
                  f"{r.get('graph_bytes_per_unit', 0):13.1f} {r.get('slots', ''):>6} {r.get('edges', ''):>8} "
                  f"{r.get('max_degree', ''):>8} {r['peak_rss_gib']:13.2f}")
            if "same_graph" in r:
                print(f"{'':24s} dense and slots give the same edges and ages: {r['same_graph']}")
        rows += size_rows
    if args.json:
        from cortexsim.io import atomic_write_json

        atomic_write_json(args.json, {"rows": rows, "steps": steps, "arch": current_arch()})


if __name__ == "__main__":
    main()
