"""Online-SOM throughput: cortexsim against MiniSom and somoclu, measured in one run.

Work: a sheet of H x W units learns 5-D uniform inputs; sigma and epsilon
decay exponentially (eqs. [8], [10]) from sigma_i = max(H, W)/8 to 1 and from
0.5 to 0.01, the same schedule for every implementation.

    python benchmarks/bench_som.py                 # both sizes, all implementations
    python benchmarks/bench_som.py --quick         # fewer steps, for a smoke test
    python benchmarks/bench_som.py --archs cpu,cuda

Each measurement runs in its own subprocess, so the peak resident memory it
reports (minus an idle baseline process that imported the same libraries) is
that implementation's alone; "B/unit" is that difference per map unit.
MiniSom and somoclu are slow on the large sheet: they run fewer steps there
(the column "steps"), and their rate is steps per second over the steps run.
somoclu is a batch SOM: it processes the same number of samples (10 epochs
over a tenth of them); its rate is sample presentations per second.

Peers: ``pip install minisom`` and ``pip install --no-build-isolation somoclu``
(somoclu builds from source and needs numpy and wheel present at build time;
on a machine with ``nvcc`` but no cuBLAS, take nvcc off PATH for that install
or its CUDA build fails and leaves somoclu unable to train).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

SIZES = {"64x64": (64, 64, 100_000), "256x256": (256, 256, 20_000)}
PEER_STEPS = {"64x64": 20_000, "256x256": 1_000}


def _data(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((n, 5)).astype(np.float32)


def _sched(h: int, w: int):
    return (max(h, w) / 8.0, 1.0), (0.5, 0.01)


def worker(impl: str, h: int, w: int, steps: int) -> dict:
    (s_i, s_f), (e_i, e_f) = _sched(h, w)
    x = _data(steps)
    out: dict = {"impl": impl, "steps": steps}
    if impl == "baseline":
        import taichi  # noqa: F401  (the same imports as the measured workers)
        import cortexsim.backend as b

        b.init("cpu")
        return out
    if impl.startswith("cortexsim"):
        import cortexsim
        from cortexsim import backend

        _, arch, mode = impl.split(":")
        backend.init(arch)
        som = cortexsim.SOM(shape=(h, w), sigma=(s_i, s_f), epsilon=(e_i, e_f), n_steps=steps,
                            topology="plane", random_state=0, arch=arch, kernel_mode=mode)
        som.partial_fit(x[:8])  # compile the kernels outside the timing
        som = cortexsim.SOM(shape=(h, w), sigma=(s_i, s_f), epsilon=(e_i, e_f), n_steps=steps,
                            topology="plane", random_state=0, arch=arch, kernel_mode=mode)
        t = time.perf_counter()
        som.partial_fit(x)
        _ = som.weights_  # synchronises the device
        dt = time.perf_counter() - t
        out["qe"] = som.quantization_error(_data(2000, 1))
    elif impl == "minisom":
        from minisom import MiniSom

        def lr(v, t, T):
            return e_i * (e_f / e_i) ** (t / T)

        def sg(v, t, T):
            return s_i * (s_f / s_i) ** (t / T)

        m = MiniSom(h, w, 5, sigma=s_i, learning_rate=e_i, random_seed=0)
        # MiniSom takes only its named decays; install the exponential ones of eqs. [8], [10]
        m._learning_rate_decay_function = lr
        m._sigma_decay_function = sg
        t = time.perf_counter()
        m.train(x, steps, random_order=False)
        dt = time.perf_counter() - t
        out["qe"] = float(m.quantization_error(_data(2000, 1)))
    elif impl == "somoclu":
        import somoclu

        m = somoclu.Somoclu(w, h, compactsupport=False, initialization="random")
        # batch SOM: the same number of sample presentations, as 10 epochs over
        # a tenth of the samples (somoclu anneals radius and scale over epochs;
        # with a single epoch its schedule divides by zero and yields NaN)
        epochs = 10
        t = time.perf_counter()
        m.train(x[: steps // epochs], epochs=epochs, radius0=s_i, radiusN=s_f, scale0=e_i, scaleN=e_f)
        dt = time.perf_counter() - t
        cb = m.codebook.reshape(-1, 5)
        xe = _data(2000, 1)
        out["qe"] = float(np.sqrt(((xe[:, None] - cb[None]) ** 2).sum(-1).min(1)).mean())
    else:
        raise SystemExit(f"unknown implementation {impl}")
    out["rate"] = steps / dt
    out["seconds"] = dt
    return out


def run_worker(impl: str, h: int, w: int, steps: int, timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--worker", impl, str(h), str(w), str(steps)]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"impl": impl, "error": f"timed out after {timeout:.0f} s"}
    if r.returncode != 0:
        return {"impl": impl, "error": (r.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", nargs=4, metavar=("IMPL", "H", "W", "STEPS"), help=argparse.SUPPRESS)
    ap.add_argument("--archs", default=None, help="cortexsim archs to measure (default: cpu + hardware GPUs)")
    ap.add_argument("--quick", action="store_true", help="a tenth of the steps")
    ap.add_argument("--sizes", default="64x64,256x256")
    ap.add_argument("--timeout", type=float, default=900.0)
    args = ap.parse_args()
    if args.worker:
        impl, h, w, steps = args.worker
        res = worker(impl, int(h), int(w), int(steps))
        res["maxrss_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(json.dumps(res))
        return

    from cortexsim import backend

    archs = args.archs.split(",") if args.archs else ["cpu"] + [a for a in ("cuda", "vulkan", "metal")
                                                                if a == backend.auto_arch()]
    print(f"machine: {os.cpu_count()} CPUs; cortexsim archs: {', '.join(archs)}")
    base = run_worker("baseline", 1, 1, 1, args.timeout)["maxrss_kb"]
    rows = []
    for size in args.sizes.split(","):
        h, w, steps = SIZES[size]
        peer_steps = PEER_STEPS[size]
        if args.quick:
            steps, peer_steps = steps // 10, max(peer_steps // 10, 100)
        impls = [(f"cortexsim:{a}:auto", steps) for a in archs]
        if "cpu" in archs:
            impls.append(("cortexsim:cpu:parallel", steps // 4))
        impls += [("minisom", peer_steps), ("somoclu", peer_steps if size == "256x256" else steps)]
        results = {}
        for impl, n in impls:
            res = run_worker(impl, h, w, n, args.timeout)
            results[impl] = res
            rows.append((size, res))
            print(f"  measured {size} {impl}: " + (f"{res['rate']:,.0f} steps/s" if "rate" in res else res["error"]),
                  flush=True)
        ms = results.get("minisom", {}).get("rate")
        for impl, res in results.items():
            res["vs_minisom"] = res["rate"] / ms if ms and "rate" in res else None
            res["bytes_per_unit"] = max(res.get("maxrss_kb", base) - base, 0) * 1024 / (h * w) if "rate" in res else None

    print()
    print(f"{'sheet':>8} {'implementation':<24} {'steps':>8} {'steps/s':>12} {'x MiniSom':>10} "
          f"{'q.error':>8} {'B/unit':>8}")
    for size, r in rows:
        if "rate" not in r:
            print(f"{size:>8} {r['impl']:<24} {'':>8} {'— ' + r['error']}")
            continue
        vs = f"{r['vs_minisom']:.1f}" if r.get("vs_minisom") else "-"
        bpu = f"{r['bytes_per_unit']:.0f}" if r.get("bytes_per_unit") is not None else "-"
        print(f"{size:>8} {r['impl']:<24} {r['steps']:>8} {r['rate']:>12,.0f} {vs:>10} "
              f"{r.get('qe', float('nan')):>8.4f} {bpu:>8}")


if __name__ == "__main__":
    main()
