"""Online-SOM throughput: cortexsim against MiniSom, numbasom and somoclu, measured in one run.

Work: a sheet of H x W units learns 5-D uniform inputs; sigma and epsilon
decay exponentially (eqs. [8], [10]) from sigma_i = max(H, W)/8 to 1 and from
0.5 to 0.01, the same schedule for every implementation.

    python benchmarks/bench_som.py                 # both sizes, all implementations
    python benchmarks/bench_som.py --quick         # fewer steps, for a smoke test
    python benchmarks/bench_som.py --archs cpu,cuda
    python benchmarks/bench_som.py --repeat 5 --impls cortexsim:cpu,numbasom   # medians, interleaved

Each measurement runs in its own subprocess, so the peak resident memory it
reports (minus an idle baseline process that imported the same libraries) is
that implementation's alone; "B/unit" is that difference per map unit.
MiniSom and somoclu are slow on the large sheet: they run fewer steps there
(the column "steps"), and their rate is steps per second over the steps run.
somoclu is a batch SOM: it processes the same number of samples (10 epochs
over a tenth of them); its rate is sample presentations per second.
numbasom (numba, one thread) has its own fixed schedule (it cannot take the
one above) and scans every unit in both the winner search and the update, so
its rate hardly depends on the schedule; its data rows are drawn at random.
``cortexsim:cpu:ordinary`` is the serial kernel with its search-ahead blocks
switched off (every step a full winner search: the serial kernel before
:mod:`cortexsim.kernels.som_candidates`; the same weights).
``cortexsim:cpu:dual`` is the two-thread exact online kernel
(``kernel_mode="dual"``, :mod:`cortexsim.kernels.som_two_core`); the machine
must have two cores free for it to pay.

Batch SOM (``--batch``; Kohonen's batch map, cortexsim ``algorithm="batch"``):
the same samples and epochs for cortexsim, intrasom and somoclu (Gaussian
neighbourhood, radius from max(H, W)/8 to 1 over the epochs, random initial
weights); the rate is samples x epochs per second.  cortexsim is timed in
``fit`` (its epochs, then the winners of the training rows, ``labels_``), after
compiling on a small fit.  intrasom is timed in its
``train`` (epochs - 1 rough epochs, then 1 fine-tuning epoch at the final
radius, after ``SOMFactory.build``), run in a temporary folder because it
writes result files into the working directory.

Peers: ``pip install minisom numbasom`` and ``pip install --no-build-isolation somoclu``
(somoclu builds from source and needs numpy and wheel present at build time;
on a machine with ``nvcc`` but no cuBLAS, take nvcc off PATH for that install
or its CUDA build fails and leaves somoclu unable to train).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time

import numpy as np

from bench_worker import run_worker  # the sibling module: benchmarks run as scripts

SIZES = {"64x64": (64, 64, 100_000), "256x256": (256, 256, 20_000)}
BATCH = {"samples": 20_000, "epochs": 10}
PEER_STEPS = {"64x64": 20_000, "256x256": 1_000}
NUMBASOM_STEPS = {"64x64": 25_000, "256x256": 2_000}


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
        ordinary = mode == "ordinary"  # the serial kernel with its search-ahead blocks off
        mode = "serial" if ordinary else mode
        som = cortexsim.SOM(shape=(h, w), sigma=(s_i, s_f), epsilon=(e_i, e_f), n_steps=steps,
                            topology="plane", random_state=0, arch=arch, kernel_mode=mode)
        som.partial_fit(x[:8])  # compile the kernels outside the timing
        if ordinary:
            from cortexsim.kernels.som import make_som_kernel

            hits = make_som_kernel.cache_info().hits
            kernel = make_som_kernel(h, w, 5, (0.0,) * 5, False, "serial", 4.0, n_match=None)
            if make_som_kernel.cache_info().hits != hits + 1:
                raise SystemExit("bench_som: could not reach the model's cached kernel for 'ordinary'")
            kernel.recheck_share = 0.0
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
    elif impl == "numbasom":
        import contextlib
        import io

        try:
            from numbasom import SOM as NumbaSOM
        except ImportError:
            raise SystemExit("numbasom is not installed (pip install numbasom); skipped")
        m = NumbaSOM(som_size=(h, w), is_torus=False)
        with contextlib.redirect_stdout(io.StringIO()):  # it prints its timings
            m.train(x[:64], 10)  # numba compiles (or loads its cache) outside the timing
            t = time.perf_counter()
            lattice = m.train(x, steps)
            dt = time.perf_counter() - t
        cb = np.asarray(lattice, np.float64).reshape(-1, 5)
        xe = _data(2000, 1)
        out["qe"] = float(np.sqrt(((xe[:, None] - cb[None]) ** 2).sum(-1).min(1)).mean())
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
    elif impl.startswith("batch-"):
        return batch_worker(impl[len("batch-"):], h, w, steps, s_i, s_f)
    else:
        raise SystemExit(f"unknown implementation {impl}")
    out["rate"] = steps / dt
    out["seconds"] = dt
    return out


def batch_worker(impl: str, h: int, w: int, n_samples: int, s_i: float, s_f: float) -> dict:
    """Batch SOM: BATCH["epochs"] epochs over n_samples 5-D samples; rate = samples x epochs / s."""
    epochs = BATCH["epochs"]
    x = _data(n_samples)
    out: dict = {"impl": f"batch-{impl}", "steps": n_samples * epochs}
    if impl.startswith("cortexsim"):
        import cortexsim
        from cortexsim import backend

        arch = impl.split(":")[1]
        backend.init(arch)
        kw = dict(shape=(h, w), topology="plane", algorithm="batch", n_epochs=epochs, sigma=(s_i, s_f),
                  random_state=0, arch=arch)
        cortexsim.SOM(**{**kw, "n_epochs": 1}).fit(x[:64])  # compile outside the timing
        som = cortexsim.SOM(**kw)
        t = time.perf_counter()
        som.fit(x)
        _ = som.weights_
        dt = time.perf_counter() - t
        out["qe"] = som.quantization_error(_data(2000, 1))
    elif impl == "intrasom":
        import tempfile

        from intrasom import SOMFactory

        os.chdir(tempfile.mkdtemp())  # intrasom writes result files into the working directory
        som = SOMFactory.build(x, mapsize=(w, h), mapshape="planar", lattice="hexa", normalization=None,
                               initialization="random", neighborhood="gaussian", training="batch")
        # its public train runs a rough and a fine phase: epochs - 1 rough ones from s_i to s_f,
        # then one fine epoch at s_f (epochs in all; its random initialisation is inside the timing)
        t = time.perf_counter()
        som.train(train_rough_len=epochs - 1, train_rough_radiusin=s_i, train_rough_radiusfin=s_f,
                  train_finetune_len=1, train_finetune_radiusin=s_f, train_finetune_radiusfin=s_f,
                  n_job=-1, save=False, summary=False)
        dt = time.perf_counter() - t
        cb = np.asarray(som.codebook.matrix, np.float64).reshape(-1, 5)
        xe = _data(2000, 1)
        out["qe"] = float(np.sqrt(((xe[:, None] - cb[None]) ** 2).sum(-1).min(1)).mean())
    elif impl == "somoclu":
        import somoclu

        m = somoclu.Somoclu(w, h, compactsupport=False, initialization="random")
        t = time.perf_counter()
        m.train(x, epochs=epochs, radius0=s_i, radiusN=s_f, scale0=1.0, scaleN=1.0)
        dt = time.perf_counter() - t
        cb = m.codebook.reshape(-1, 5)
        xe = _data(2000, 1)
        out["qe"] = float(np.sqrt(((xe[:, None] - cb[None]) ** 2).sum(-1).min(1)).mean())
    else:
        raise SystemExit(f"unknown batch implementation {impl}")
    out["rate"] = n_samples * epochs / dt
    out["seconds"] = dt
    return out


def batch_table(archs: list[str], quick: bool, timeout: float) -> None:
    """The batch SOM on 64 x 64: cortexsim against intrasom and somoclu, the same run."""
    n = BATCH["samples"] // (10 if quick else 1)
    results = {}
    for impl in [f"batch-cortexsim:{a}" for a in archs] + ["batch-intrasom", "batch-somoclu"]:
        res = run_worker(__file__, impl, 64, 64, n, timeout)
        results[impl] = res
        print(f"  measured 64x64 {impl}: " + (f"{res['rate']:,.0f} samples/s" if "rate" in res else res["error"]),
              flush=True)
    peers = [r["rate"] for k, r in results.items() if "cortexsim" not in k and "rate" in r]
    best = max(peers) if peers else None
    print(f"\nbatch SOM, 64x64, {n:,} samples x {BATCH['epochs']} epochs")
    print(f"{'implementation':<24} {'samples/s':>12} {'x best peer':>12} {'q.error':>8}")
    for impl, r in results.items():
        if "rate" not in r:
            print(f"{impl:<24} — {r['error']}")
            continue
        vs = f"{r['rate'] / best:.1f}" if best else "-"
        print(f"{impl:<24} {r['rate']:>12,.0f} {vs:>12} {r.get('qe', float('nan')):>8.4f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", nargs=4, metavar=("IMPL", "H", "W", "STEPS"), help=argparse.SUPPRESS)
    ap.add_argument("--archs", default=None, help="cortexsim archs to measure (default: cpu + hardware GPUs)")
    ap.add_argument("--quick", action="store_true", help="a tenth of the steps")
    ap.add_argument("--sizes", default="64x64,256x256")
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--batch", action="store_true", help="also measure the batch SOM against intrasom and somoclu")
    ap.add_argument("--batch-only", action="store_true", help="only the batch SOM table")
    ap.add_argument("--repeat", type=int, default=1,
                    help="rounds over all implementations, interleaved; the table gives each one's median "
                         "and range (on a shared, noisy host single runs vary by 1.5x)")
    ap.add_argument("--impls", default=None,
                    help="comma-separated prefixes of the implementations to run (e.g. cortexsim,numbasom)")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error("--repeat must be >= 1")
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
    if args.batch_only:
        batch_table(archs, args.quick, args.timeout)
        return
    base = run_worker(__file__, "baseline", 1, 1, 1, args.timeout)["maxrss_kb"]
    rows = []
    for size in args.sizes.split(","):
        h, w, steps = SIZES[size]
        peer_steps = PEER_STEPS[size]
        if args.quick:
            steps, peer_steps = steps // 10, max(peer_steps // 10, 100)
        impls = [(f"cortexsim:{a}:auto", steps) for a in archs]
        if "cpu" in archs:
            impls += [("cortexsim:cpu:ordinary", steps), ("cortexsim:cpu:dual", steps),
                      ("cortexsim:cpu:parallel", steps // 4)]
        numba_steps = NUMBASOM_STEPS[size] // (10 if args.quick else 1)
        impls += [("minisom", peer_steps), ("numbasom", numba_steps),
                  ("somoclu", peer_steps if size == "256x256" else steps)]
        if args.impls:
            impls = [(i, n) for i, n in impls if i.startswith(tuple(args.impls.split(",")))]
        runs: dict[str, list[dict]] = {impl: [] for impl, _ in impls}
        for _round in range(args.repeat):
            for impl, n in impls:
                res = run_worker(__file__, impl, h, w, n, args.timeout)
                runs[impl].append(res)
                print(f"  measured {size} {impl}: "
                      + (f"{res['rate']:,.0f} steps/s" if "rate" in res else res["error"]), flush=True)
        results = {}
        for impl, got in runs.items():
            rated = sorted((r for r in got if "rate" in r), key=lambda r: r["rate"])
            res = dict(rated[(len(rated) - 1) // 2]) if rated else got[-1]  # the median run (lower middle)
            if rated:
                res["rate_min"], res["rate_max"] = rated[0]["rate"], rated[-1]["rate"]
            results[impl] = res
            rows.append((size, res))
        ms = results.get("minisom", {}).get("rate")
        nb = results.get("numbasom", {}).get("rate")
        for impl, res in results.items():
            res["vs_minisom"] = res["rate"] / ms if ms and "rate" in res else None
            res["vs_numbasom"] = res["rate"] / nb if nb and "rate" in res else None
            res["bytes_per_unit"] = max(res.get("maxrss_kb", base) - base, 0) * 1024 / (h * w) if "rate" in res else None

    print()
    rate_head = "steps/s" if args.repeat == 1 else f"median of {args.repeat}"
    print(f"{'sheet':>8} {'implementation':<24} {'steps':>8} {rate_head:>12} {'x MiniSom':>10} "
          f"{'x numbasom':>10} {'q.error':>8} {'B/unit':>8}" + ("  range" if args.repeat > 1 else ""))
    for size, r in rows:
        if "rate" not in r:
            print(f"{size:>8} {r['impl']:<24} {'':>8} {'— ' + r['error']}")
            continue
        vs = f"{r['vs_minisom']:.1f}" if r.get("vs_minisom") else "-"
        vn = f"{r['vs_numbasom']:.1f}" if r.get("vs_numbasom") else "-"
        bpu = f"{r['bytes_per_unit']:.0f}" if r.get("bytes_per_unit") is not None else "-"
        spread = f"  {r['rate_min']:,.0f}–{r['rate_max']:,.0f}" if args.repeat > 1 else ""
        print(f"{size:>8} {r['impl']:<24} {r['steps']:>8} {r['rate']:>12,.0f} {vs:>10} {vn:>10} "
              f"{r.get('qe', float('nan')):>8.4f} {bpu:>8}{spread}")
    if args.batch:
        batch_table(archs, args.quick, args.timeout)


if __name__ == "__main__":
    main()
