"""GCAL time per iteration: cortexsim's Taichi kernels against a numpy implementation, measured
in one run, beside Topographica's published figure.

Work: one GCAL iteration (Stevens, Law, Antolík & Bednar 2013) at the CPU preset's
densities (scenes/gcal.toml: V1 48, LGN and retina 24 on 1 x 1): render two elongated
Gaussians, LGN ON/OFF with gain control, 16 V1 settling steps, Hebbian learning with
normalisation and the homeostatic threshold.

    python benchmarks/bench_gcal.py                 # the preset's density, 300 iterations
    python benchmarks/bench_gcal.py --quick         # a smoke test
    python benchmarks/bench_gcal.py --density 98 --arch cuda

Peers: the numpy implementation is tests/gcal_reference.py (float64, whole-sheet shifts:
an independent transcription of the equations, not an optimised code).  Topographica
0.9.8 runs only on Python 2 and is not run here: its GCAL notebook reports about 7
minutes for 20,000 iterations at its demo density on an Intel i5, i.e. ~21 ms per
iteration; that row is a published figure from other hardware, not a measurement.
The CPU time column is the process's user+system time per iteration (all threads).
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


def _time_cortexsim(density: float, n: int, arch: str) -> tuple[float, float, float]:
    """(wall ms/iter, cpu ms/iter, compile+first-iteration s)."""
    from cortexsim import backend
    from cortexsim.models.gcal import GCAL

    backend.init(arch)
    m = GCAL(v1_density=density, n_iterations=n, random_state=0, arch=arch)
    t0 = time.perf_counter()
    m.initialize()
    m.train_steps(None, 2)
    first = time.perf_counter() - t0
    w0, c0 = time.perf_counter(), time.process_time()
    m.train_steps(None, n)
    _ = m.threshold_  # waits for the device
    return (time.perf_counter() - w0) / n * 1e3, (time.process_time() - c0) / n * 1e3, first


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
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--numpy-iterations", type=int, default=5)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--quick", action="store_true", help="a few iterations only")
    args = ap.parse_args(argv)
    density = _preset_density() if args.density is None else args.density
    n = 20 if args.quick else args.iterations
    n_np = 1 if args.quick else args.numpy_iterations
    wall, cpu, first = _time_cortexsim(density, n, args.arch)
    np_ms = _time_numpy(density, n_np)
    print(f"GCAL, V1 density {density:g} on 1 x 1 (LGN, retina 24), 16 settling steps; "
          f"cortexsim compile + 2 iterations: {first:.1f} s")
    print(f"{'implementation':<44} {'ms/iter':>9} {'cpu ms/iter':>12} {'cortexsim faster by':>20}")
    print(f"{'cortexsim (' + args.arch + f', {n} iterations)':<44} {wall:9.2f} {cpu:12.2f} {'1.0x':>20}")
    print(f"{f'numpy reference ({n_np} iterations)':<44} {np_ms:9.1f} {'':>12} {np_ms / wall:19.1f}x")
    print(f"{'Topographica 0.9.8 (published, other hardware)':<44} {TOPOGRAPHICA_MS:9.1f} {'':>12} "
          f"{TOPOGRAPHICA_MS / wall:19.1f}x")
    print("Topographica's figure is from its GCAL notebook (~7 min / 20,000 iterations, Intel i5, its demo "
          "density); not measured here.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
