"""SOM queries on many samples: quantization and topographic error streamed in chunks.

Issue 20 asks that ``quantization_error`` and ``topographic_error`` over
>= 10^7 samples neither run out of memory nor take hours.  This trains a 64 x 64
map on 20,000 samples, writes ``--samples`` rows (default 10^7, 5-D float32,
200 MB) to a ``numpy.memmap`` in a temporary folder, and times both errors over
the memmap, printing the peak of the memory numpy allocates meanwhile
(``tracemalloc``, which sees numpy's buffers but not the memmap's file pages, which
the kernel may drop): the queries read the memmap in chunks of 65,536 rows, so that
peak should be about a chunk's work space, not the data's size.  A peer measured in the same
run: MiniSom's ``quantization_error`` on 50,000 rows (it holds a rows x units
distance matrix, 30 GiB for 10^6 rows; its own weights, so only its rate is compared), and numpy's dense distances on a 100,000-row slice, both as rows per second.

    PYTHONPATH=. python benchmarks/bench_som_queries.py [--samples 10000000] [--quick]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from cortexsim import SOM


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--quick", action="store_true", help="10^5 samples")
    ap.add_argument("--arch", default="cpu")
    args = ap.parse_args()
    n = 100_000 if args.quick else args.samples
    rng = np.random.default_rng(0)
    train = rng.random((20_000, 5), dtype=np.float32)
    som = SOM(shape=(64, 64), n_steps=100_000, sigma=(8.0, 1.0), epsilon=(0.5, 0.01), random_state=0,
              arch=args.arch).fit(train)
    som.quantization_error(train[:1000])  # compile the query kernels before timing
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "samples.f32"
        data = np.memmap(path, dtype=np.float32, mode="w+", shape=(n, 5))
        for lo in range(0, n, 1_000_000):
            hi = min(n, lo + 1_000_000)
            data[lo:hi] = np.random.default_rng(lo).random((hi - lo, 5), dtype=np.float32)
        data.flush()
        data = np.memmap(path, dtype=np.float32, mode="r", shape=(n, 5))
        tracemalloc.start()
        t0 = time.perf_counter()
        qe = som.quantization_error(data)
        t_qe = time.perf_counter() - t0
        t0 = time.perf_counter()
        te = som.topographic_error(data)
        t_te = time.perf_counter() - t0
        peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        # MiniSom's query holds a rows x units float64 distance matrix (10^6 rows: 30 GiB here)
        n_peer = min(max(n // 10, 1000), 50_000)
        peer = None
        try:
            from minisom import MiniSom
            ms = MiniSom(64, 64, 5, random_seed=0)
            ms.random_weights_init(train)  # its own weights: only its speed is compared
            t0 = time.perf_counter()
            qe_ms = ms.quantization_error(np.asarray(data[:n_peer], dtype=np.float64))
            peer = (n_peer / (time.perf_counter() - t0), qe_ms)
        except ImportError:
            print("minisom not installed: its row is skipped")
        w = som.weights_.reshape(-1, som.weights_.shape[-1])
        chunk = np.asarray(data[:100_000])
        t0 = time.perf_counter()
        d2 = (chunk * chunk).sum(1)[:, None] - 2 * chunk @ w.T + (w * w).sum(1)[None, :]
        qe_np = float(np.sqrt(np.maximum(d2.min(1), 0)).mean())
        numpy_rate = chunk.shape[0] / (time.perf_counter() - t0)
    print(f"64x64 SOM, {n:,} 5-D float32 samples in a memmap ({n * 20 / 1e6:.0f} MB), arch {args.arch}")
    print(f"{'query':<28s}{'rows/s':>12s}{'time s':>9s}{'value':>10s}")
    print(f"{'cortexsim quantization_error':<28s}{n / t_qe:12,.0f}{t_qe:9.1f}{qe:10.4f}")
    print(f"{'cortexsim topographic_error':<28s}{n / t_te:12,.0f}{t_te:9.1f}{te:10.4f}")
    if peer is not None:
        print(f"{'MiniSom quantization_error':<28s}{peer[0]:12,.0f}{n_peer / peer[0]:9.1f}{'-':>10s}"
              f"   ({n_peer:,} rows in memory, untrained weights; cortexsim {n / t_qe / peer[0]:.1f}x)")
    print(f"{'numpy dense distances':<28s}{numpy_rate:12,.0f}{'':>9s}{qe_np:10.4f}   (first 100,000 rows; "
          f"cortexsim {n / t_qe / numpy_rate:.1f}x)")
    print(f"peak memory numpy allocated during the two queries: {peak_mb:,.1f} MB "
          f"(for {n * 20 / 1e6:,.0f} MB of samples)")


if __name__ == "__main__":
    main()
