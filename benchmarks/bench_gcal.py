"""GCAL time per iteration: cortexsim's Taichi kernels against a numpy implementation, measured
in one run, beside Topographica's published figure.

Work: one GCAL iteration (Stevens, Law, Antolík & Bednar 2013) at the CPU preset's
densities (scenes/gcal.toml: V1 48, LGN and retina 24 on 1 x 1): render two elongated
Gaussians, LGN ON/OFF with gain control, 16 V1 settling steps, Hebbian learning with
normalisation and the homeostatic threshold.

    python benchmarks/bench_gcal.py                 # the preset's density, 768 iterations
    python benchmarks/bench_gcal.py --quick         # a smoke test
    python benchmarks/bench_gcal.py --warmup 3000   # timed once the map has begun to form
    python benchmarks/bench_gcal.py --density 98 --arch cuda

Peers, measured in the same run: on the CPU, the default runs a block of V1 iterations
in one launch on two threads (kernels/gcal_two_core.py); beside it the same kernels as one
launch per stage (the compute graph the GPU runs: ``train(two_core=False)``), the dense
settling loop (every lateral connection: ``GCALNetwork(sparse=False)``), and the numpy
implementation of tests/gcal_reference.py (float64, whole-sheet shifts: an independent
transcription of the equations, not an optimised code).  Topographica
0.9.8 runs only on Python 2 and is not run here: its GCAL notebook reports about 7
minutes for 20,000 iterations at its demo density on an Intel i5, i.e. ~21 ms per
iteration; that row is a published figure from other hardware, not a measurement.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TOPOGRAPHICA_MS = 7 * 60 * 1000 / 20_000  # published: ~7 min per 20,000 iterations (Intel i5)


def _preset_density() -> float:
    from cortexsim.presets import load_preset

    return float(load_preset(ROOT / "scenes" / "gcal.toml")["gcal"]["v1_density"])


def _time_cortexsim(density: float, n: int, arch: str, chunk: int, warmup: int) -> tuple[dict, float, float]:
    """The implementations on the same initial weights and stimuli, in alternating chunks of
    ``chunk`` iterations (so a shared machine's load falls on all alike).  Returns ({"default": ...,
    "graph": ... (CPU only), "dense": ...} each (mean, median chunk, best chunk) wall ms/iteration,
    rendering the stimuli included), the compile + first-iterations time, and the default path's
    fraction of V1 units active after settling.  ``warmup``: iterations trained first (untimed; both paths start from
    those weights), since V1's activity, and so the sparse path's work, falls as the map forms."""
    from cortexsim import backend
    from cortexsim.models.gcal import GCAL
    from cortexsim.models.gcal_network import GCALNetwork

    backend.init(arch)
    m = GCAL(v1_density=density, n_iterations=n, random_state=0, arch=arch).initialize()
    geom, params, src = m.geometry_, m.params_, m.source_
    if warmup:
        m.train_steps(None, warmup)
    start_state = m.get_state()
    stimuli = m.block_stimuli(warmup // 4096 + 1)
    t0 = time.perf_counter()
    on_cpu = arch == "cpu"
    kinds = {"default": (True, on_cpu), "graph": (True, False), "dense": (False, on_cpu)}
    if not on_cpu:
        kinds.pop("graph")  # the default is the graph there
    nets = {}
    for kind, (sparse, _two) in kinds.items():
        net = GCALNetwork(geom, params, sparse=sparse)
        net.set_arrays(start_state)
        net.train(src.render(stimuli[:2], geom.retina_centres), two_core=_two)
        nets[kind] = net
    nets["dense"].theta.to_numpy()
    first = time.perf_counter() - t0
    times: dict[str, list[float]] = {k: [] for k in nets}
    active = []
    for start in range(2, n + 2, chunk):
        part = stimuli[start % len(stimuli):][:chunk]
        for kind, net in nets.items():
            w0 = time.perf_counter()
            net.train(src.render(part, geom.retina_centres), two_core=kinds[kind][1])
            net.theta.to_numpy()  # waits for the device
            times[kind].append((time.perf_counter() - w0) / len(part) * 1e3)
        active.append(float(np.mean(nets["default"].v1_activity() > 0)))
    out = {k: (float(np.mean(v)), float(np.median(v)), float(np.min(v))) for k, v in times.items()}
    return out, first, float(np.mean(active))


def _time_numpy(density: float, n: int) -> float:
    sys.path.insert(0, str(ROOT / "tests"))
    from gcal_reference import iteration_reference

    from cortexsim.features.gcal_stimuli import ElongatedGaussians
    from cortexsim.kernels.gcal_geometry import make_geometry
    from cortexsim.models.gcal_network import GCALParams, initial_weights, lgn_kernels

    geom = make_geometry(v1_density=density)
    p = GCALParams()
    dog, gcw = lgn_kernels(geom, p)
    N = geom.n_v1 ** 2
    state = {**initial_weights(geom, p, np.random.default_rng(0)),
             "theta": np.full(N, p.theta_init), "avg": np.full(N, p.mu)}
    src = ElongatedGaussians()
    imgs = src.render(src.sample(n, np.random.default_rng(1)), geom.retina_centres)
    t0 = time.perf_counter()
    for i in range(n):
        _, state = iteration_reference(geom, p, imgs[i], dog, gcw, state)
    return (time.perf_counter() - t0) / n * 1e3


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--density", type=float, default=None, help="V1 density (default: scenes/gcal.toml's)")
    ap.add_argument("--iterations", type=int, default=768)
    ap.add_argument("--numpy-iterations", type=int, default=5)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--chunk", type=int, default=256,
                    help="iterations per timed chunk (training's: the LGN and V1 of 256 iterations a launch each)")
    ap.add_argument("--warmup", type=int, default=0,
                    help="iterations trained before timing (e.g. 3000: a forming map, sparser activity)")
    ap.add_argument("--quick", action="store_true", help="a few iterations only")
    args = ap.parse_args(argv)
    density = _preset_density() if args.density is None else args.density
    n = 20 if args.quick else args.iterations
    n_np = 1 if args.quick else args.numpy_iterations
    timed, first, active = _time_cortexsim(density, n, args.arch, args.chunk, 0 if args.quick else args.warmup)
    np_ms = _time_numpy(density, n_np)
    base = timed["default"][0]
    print(f"GCAL, V1 density {density:g} on 1 x 1 (LGN, retina 24), 16 settling steps, {n} iterations each "
          f"in alternating chunks of {args.chunk} ({args.arch}) after {args.warmup} untimed; "
          f"compile + 2 iterations: {first:.1f} s; "
          f"V1 units active after settling: {100 * active:.1f} %")
    print(f"{'implementation':<58} {'ms/iter':>8} {'median':>8} {'best':>8} {'the default faster by':>27}")
    labels = {"default": "cortexsim, the default" + (" (two threads, a launch per block)" if args.arch == "cpu" else ""),
              "graph": "cortexsim, a launch per stage (the GPU's path)",
              "dense": "cortexsim, dense settling (every connection)"}
    for kind, (mean, med, best) in timed.items():
        name = labels[kind]
        print(f"{name:<58} {mean:8.2f} {med:8.2f} {best:8.2f} {mean / base:26.1f}x")
    print(f"{f'numpy reference ({n_np} iterations)':<58} {np_ms:8.1f} {'':>8} {'':>8} {np_ms / base:26.1f}x")
    print(f"{'Topographica 0.9.8 (published, other hardware)':<58} {TOPOGRAPHICA_MS:8.1f} {'':>8} {'':>8} "
          f"{TOPOGRAPHICA_MS / base:26.1f}x")
    print("ms/iter: mean wall-clock time per iteration, rendering the stimuli included; median and best: of the "
          "chunks.  Topographica's figure is from its GCAL notebook (~7 min / 20,000 iterations, Intel i5, its demo "
          "density); not measured here.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
