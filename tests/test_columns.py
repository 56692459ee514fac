"""The kernels' column copies of a codebook (cortexsim/kernels/columns.py).

The serial and two-thread online-SOM kernels work on a copy of the weights in
one field per dimension; the results against numpy and against each other are
checked in test_kernels_som, test_som_candidates and test_som_two_core.  Here:
the copy round-trips exactly, and a collected owner's fields are freed (a test
run builds hundreds of sheets, each with its own columns).
"""

import gc
import resource

import numpy as np
import taichi as ti

from cortexsim.kernels.columns import WorkingColumns, make_column_copies


def test_columns_round_trip_the_weights_exactly(arch):
    n, d = 37, 3
    cols = WorkingColumns(n, d)
    load, store = make_column_copies(cols)

    @ti.kernel
    def copy_through(a: ti.types.ndarray(dtype=ti.f32, ndim=2), b: ti.types.ndarray(dtype=ti.f32, ndim=2)):
        load(a)
        store(b)

    cols.allocate()
    a = np.random.default_rng(0).standard_normal((n, d)).astype(np.float32)
    a[3, 1] = np.nan  # copied, not computed on: the bits come back
    b = np.zeros_like(a)
    copy_through(a, b)
    np.testing.assert_array_equal(b, a)
    np.testing.assert_array_equal(np.stack([f.to_numpy() for f in cols.fields], axis=1), a)


def test_collected_columns_are_freed(cpu):
    # Taichi zero-fills a new field, so an allocation is resident at once: 40 columns of
    # 16 MB kept would grow the peak by 640 MB; freed, each new one reuses the last one's memory
    n, d, rounds = 2_000_000, 2, 40
    mb = n * d * 4 / 2**20
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    for _ in range(rounds):
        cols = WorkingColumns(n, d)
        cols.allocate()
        assert cols.allocated and len(cols.fields) == d
        del cols
        gc.collect()
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - before
    assert grown < rounds * mb / 4, f"peak memory grew {grown:.0f} MB over {rounds} columns of {mb:.0f} MB"
