"""One command for the first GPU: correctness against the CPU kernels, then speed.

(a) Correctness, same seed on both: a 256 x 256 online SOM for 10,000 steps,
    the CPU's serial kernel against the device's parallel mode (winners
    identical step by step, weights within ``--atol``); a neural gas and a TRN
    (winner and second winner identical every step, weights within ``--atol``,
    the TRN's edges and ages identical).
(b) Speed on the device (kernel_mode auto): online SOM steps/s at 256^2,
    512^2, 1024^2, 2048^2 (sigma = 2, the long late phase); neural gas and TRN
    at N = 10^4, 10^5, 10^6 (their first steps: lambda ~ 10, K = 93); the
    elastic net at 128^2; GCAL iterations/s where ``cortexsim.kernels.gcal``
    imports.  Sizes whose memory estimate (cortexsim.memory) exceeds the
    device's are skipped, and the table says why.
(c) One JSON (``--json``) and one table.

    PYTHONPATH=. python benchmarks/gpu_check.py [--arch cuda] [--small] [--json gpu_check.json]

``--small`` runs only the correctness part at small sizes (CI runs it on
lavapipe: ``--arch vulkan --small``); ``--arch cpu`` is a dry run on the CPU
(the parallel mode stands in for the device's).  Exit status 1 if a
correctness check fails.
"""

from __future__ import annotations

import argparse
import platform
import shutil
import subprocess
import sys
import time
from typing import Any, Callable

import numpy as np

from cortexsim import backend
from cortexsim.features.base import ArraySource
from cortexsim.memory import format_bytes, gpu_memory_bytes, host_memory_bytes, map_bytes
from cortexsim.run_estimate import probe_rate

FULL = {"som_side": 256, "som_steps": 10_000, "ng_units": 2000, "ng_steps": 4000,
        "som_sizes": [256, 512, 1024, 2048], "ng_sizes": [10_000, 100_000, 1_000_000], "en_side": 128}
SMALL = {"som_side": 24, "som_steps": 2048, "ng_units": 200, "ng_steps": 1024}
SOM_DIM = 5
NG_DIM = 3
CHUNK = 1024  # steps per call in the correctness runs: inside one 4096-step block, so one kernel chunk


def device_name(arch: str) -> str:
    """The card's name (nvidia-smi) for cuda, else the CPU's or the arch's."""
    if arch == "cuda" and shutil.which("nvidia-smi"):
        try:
            return subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
                                  capture_output=True, text=True, timeout=10, check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            pass
    return f"{arch} ({platform.processor() or platform.machine()})"


def fits(arch: str, n_units: int, dim: int, n_graph_units: int = 0) -> str | None:
    """None if the estimate fits this machine, else why not."""
    host, device = map_bytes(n_units, dim, n_graph_units=n_graph_units)
    have = host_memory_bytes()
    if have is not None and host > have / 2:  # the CPU reference and the temporaries need room too
        return f"needs {format_bytes(host)} of host memory, half of {format_bytes(have)} is the limit here"
    gpu = gpu_memory_bytes() if arch == "cuda" else None
    if gpu is not None and device > 0.8 * gpu:
        return f"needs {format_bytes(device)} of GPU memory, 80% of {format_bytes(gpu)} is the limit"
    return None


# ------------------------------------------------------------------ correctness
def _som_run(side: int, steps: int, mode: str) -> tuple[np.ndarray, np.ndarray]:
    from cortexsim.models.som import SOM

    x = np.random.default_rng(0).random((20_000, SOM_DIM)).astype(np.float32)
    src = ArraySource(x)
    m = SOM(shape=(side, side), n_steps=steps, sigma=(side / 8.0, 1.0), epsilon=(0.3, 0.02),
            random_state=1, kernel_mode=mode).initialize(src)
    winners = []
    while m.t_ < steps:
        m.train_steps(src, min(CHUNK, steps - m.t_))
        winners.append(m.last_winners_.copy())
    w = np.concatenate(winners)
    if len(w) != steps:
        raise RuntimeError(f"collected {len(w)} winners for {steps} steps")
    return w, m.weights_


def _gas_run(cls, n: int, steps: int, mode: str) -> dict[str, np.ndarray]:
    x = np.random.default_rng(2).random((10_000, NG_DIM)).astype(np.float32)
    src = ArraySource(x)
    m = cls(n_units=n, n_steps=steps, random_state=3, kernel_mode=mode).initialize(src)
    first, second = [], []
    while m.t_ < steps:
        m.train_steps(src, min(CHUNK, steps - m.t_))
        first.append(m.last_winners_.copy())
        second.append(m.last_second_winners_.copy())
    out = {"winners": np.concatenate(first), "second": np.concatenate(second), "weights": m.cluster_centers_}
    if hasattr(m, "edges_"):
        out["edges"] = np.concatenate([m.edges_, m.edge_ages_[:, None]], axis=1)
    return out


def _first_mismatch(a: np.ndarray, b: np.ndarray) -> int | None:
    bad = np.flatnonzero(a != b)
    return int(bad[0]) if bad.size else None


def correctness(arch: str, sizes: dict[str, int], atol: float) -> list[dict[str, Any]]:
    """The checks of (a): the CPU serial kernel first, then the device's parallel mode."""
    from cortexsim.models.neural_gas import NeuralGas
    from cortexsim.models.trn import TopologyRepresentingNetwork

    side, steps, n, ng_steps = sizes["som_side"], sizes["som_steps"], sizes["ng_units"], sizes["ng_steps"]
    backend.init("cpu")
    ref_som = _som_run(side, steps, "serial")
    ref_ng = _gas_run(NeuralGas, n, ng_steps, "serial")
    ref_trn = _gas_run(TopologyRepresentingNetwork, n, ng_steps, "serial")
    backend.init(arch)
    dev_som = _som_run(side, steps, "parallel")
    dev_ng = _gas_run(NeuralGas, n, ng_steps, "parallel")
    dev_trn = _gas_run(TopologyRepresentingNetwork, n, ng_steps, "parallel")
    rows = []
    miss = _first_mismatch(ref_som[0], dev_som[0])
    err = float(np.abs(ref_som[1] - dev_som[1]).max())
    rows.append({"check": f"SOM {side}x{side}, {steps} steps: winners", "ok": miss is None,
                 "detail": "identical" if miss is None else f"first differ at step {miss}"})
    rows.append({"check": f"SOM {side}x{side}: weights", "ok": err <= atol, "detail": f"max |diff| {err:.2e}"})
    for name, ref, dev in (("neural gas", ref_ng, dev_ng), ("TRN", ref_trn, dev_trn)):
        m1 = _first_mismatch(ref["winners"], dev["winners"])
        m2 = _first_mismatch(ref["second"], dev["second"])
        ok = m1 is None and m2 is None
        rows.append({"check": f"{name} N={n}, {ng_steps} steps: ranks 0 and 1", "ok": ok,
                     "detail": "identical" if ok else f"first differ at step {min(v for v in (m1, m2) if v is not None)}"})
        e = float(np.abs(ref["weights"] - dev["weights"]).max())
        rows.append({"check": f"{name}: weights", "ok": e <= atol, "detail": f"max |diff| {e:.2e}"})
        if "edges" in ref:
            same = ref["edges"].shape == dev["edges"].shape and np.array_equal(ref["edges"], dev["edges"])
            rows.append({"check": f"{name}: edges and ages", "ok": bool(same),
                         "detail": f"{len(ref['edges'])} vs {len(dev['edges'])} edges"})
    return rows


# ------------------------------------------------------------------------ speed
def _speed_case(label: str, n_units: int, dim: int, make: Callable[[], Any], source, budget_s: float,
                arch: str, n_graph_units: int = 0, unit: str = "steps/s") -> dict[str, Any]:
    why = fits(arch, n_units, dim, n_graph_units)
    if why is not None:
        return {"case": label, "rate": None, "unit": unit, "skipped": why}
    t = time.perf_counter()
    model = make().initialize(source)
    probe = probe_rate(model, source, 10 ** 9, budget_s)
    return {"case": label, "rate": probe["steps_per_s"], "unit": unit, "timed": probe["timed_steps"],
            "wall_s": round(time.perf_counter() - t, 1)}


def gcal_case(budget_s: float) -> dict[str, Any]:
    """GCAL iterations/s (the optional entry: skipped where cortexsim.kernels.gcal does not import)."""
    try:
        import cortexsim.kernels.gcal  # noqa: F401
        from cortexsim.models.gcal import GCAL
    except ImportError as exc:
        return {"case": "GCAL", "rate": None, "unit": "iterations/s", "skipped": f"cortexsim.kernels.gcal: {exc}"}
    model = GCAL(random_state=0).initialize()
    probe = probe_rate(model, None, 10 ** 9, budget_s)
    return {"case": "GCAL (default densities)", "rate": probe["steps_per_s"], "unit": "iterations/s",
            "timed": probe["timed_steps"]}


def speed(arch: str, budget_s: float) -> list[dict[str, Any]]:
    from cortexsim.models.elastic_net import ElasticNet
    from cortexsim.models.neural_gas import NeuralGas
    from cortexsim.models.som import SOM
    from cortexsim.models.trn import TopologyRepresentingNetwork

    backend.init(arch)
    rng = np.random.default_rng(5)
    som_src = ArraySource(rng.random((65_536, SOM_DIM)).astype(np.float32))
    ng_src = ArraySource(rng.random((65_536, NG_DIM)).astype(np.float32))
    rows = []
    for side in FULL["som_sizes"]:
        rows.append(_speed_case(f"online SOM {side}x{side}, sigma 2", side * side, SOM_DIM,
                                lambda s=side: SOM(shape=(s, s), n_steps=10 ** 7, sigma=2.0, epsilon=0.02,
                                                   random_state=0), som_src, budget_s, arch))
    for n in FULL["ng_sizes"]:
        rows.append(_speed_case(f"neural gas N={n:,}", n, NG_DIM,
                                lambda n=n: NeuralGas(n_units=n, n_steps=40 * n, random_state=0),
                                ng_src, budget_s, arch))
        rows.append(_speed_case(f"TRN N={n:,} (adjacency slots)", n, NG_DIM,
                                lambda n=n: TopologyRepresentingNetwork(n_units=n, n_steps=40 * n, random_state=0),
                                ng_src, budget_s, arch, n_graph_units=n))
    side = FULL["en_side"]
    rows.append(_speed_case(f"elastic net {side}x{side}", side * side, SOM_DIM,
                            lambda: ElasticNet(shape=(side, side), n_steps=10 ** 6, random_state=0),
                            som_src, budget_s, arch))
    rows.append(gcal_case(budget_s))
    return rows


def print_table(device: str, checks: list[dict[str, Any]], rates: list[dict[str, Any]]) -> None:
    print(f"\ncortexsim gpu_check on {device}")
    print(f"{'correctness check':52s} {'result':6s}  detail")
    for r in checks:
        print(f"{r['check']:52s} {'ok' if r['ok'] else 'FAIL':6s}  {r['detail']}")
    if rates:
        print(f"\n{'speed':44s} {'rate':>12s}  unit")
        for r in rates:
            rate = f"{r['rate']:12,.0f}" if r["rate"] is not None else f"{'skipped':>12s}"
            print(f"{r['case']:44s} {rate}  {r['unit']}" + (f"  ({r['skipped']})" if r.get("skipped") else ""))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", default="cuda", help="the device's Taichi arch: cuda (default), vulkan, metal, cpu")
    ap.add_argument("--small", action="store_true", help="only the correctness part, at small sizes (CI)")
    ap.add_argument("--atol", type=float, default=1e-4, help="weights tolerance (default 1e-4)")
    ap.add_argument("--budget", type=float, default=2.0, help="timed seconds per speed case (default 2)")
    ap.add_argument("--json", default="gpu_check.json", help="where the JSON goes (default gpu_check.json)")
    args = ap.parse_args(argv)
    from cortexsim.io import atomic_write_json, versions

    if not backend.is_available(args.arch):
        print(f"gpu_check: arch {args.arch!r} is not available here (have: {', '.join(backend.available_archs())})",
              file=sys.stderr)
        return 2
    device = device_name(args.arch)
    sizes = SMALL if args.small else FULL
    checks = correctness(args.arch, sizes, args.atol)
    rates = [] if args.small else speed(args.arch, args.budget)
    for r in rates:
        if r.get("skipped"):
            print(f"skipped {r['case']}: {r['skipped']}")
    print_table(device, checks, rates)
    atomic_write_json(args.json, {"device": device, "arch": args.arch, "small": args.small, "sizes": sizes,
                                  "atol": args.atol, "correctness": checks, "speed": rates, "versions": versions()})
    print(f"\nwrote {args.json}")
    return 0 if all(r["ok"] for r in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
