"""Batch neural gas (Martinetz, Berkovich & Schulten 1993; Cottrell, Hammer,
Hasenfuss & Villmann 2006).

Neural gas minimises (up to a constant factor) the rank-weighted quantisation error

    E = sum_i sum_m h(k_im) ||v_m - w_i||^2,   h(k) = exp(-k / lambda),

with k_im in {0, ..., N-1} the rank of unit i in distance to sample v_m
(Martinetz et al. 1993; ties rank by unit index, as numpy's stable argsort).
Batch NG (Cottrell et al. 2006) alternates the two minimisations: ranks for
fixed prototypes, then, for fixed ranks, dE/dw_i = 0, so one epoch sets

    w_i = sum_m h(k_im) v_m / sum_m h(k_im)

for every unit: the fixed point of the online rule's expected step at this
lambda, reached in one pass instead of many online steps.  The ranks come
from the same K-nearest cut-off as the online kernel (:mod:`.select`): units
ranked K or further by a sample get no weight from it.  Non-periodic inputs
only (a mean does not wrap).

Determinism.  The sums over m are float32 on the device.  Adding them with
atomics from many threads (as this module once did) makes their order, and
so the last bits of w, depend on thread scheduling: two runs of the same
config and seed differed.  Here every partial sum has one owner thread and
a fixed order of terms, set by the data's shape alone (never by the thread
count or the backend's scheduling):

1. ranks, parallel over samples: sample m's K nearest units, in rank order,
   into its own row of a scratch table;
2. block sums, parallel over blocks of BLOCK consecutive samples: one thread
   adds its block's h(k) v_m and h(k), sample by sample and rank by rank,
   into the block's own (N, D + 1) slice of a partial-sum table;
3. unit sums, parallel over (unit, component): the block partials in block
   order.

Then the chunks of samples (``chunk``) are added in order in float64 (numpy).
Every loop stays short, which Mesa's lavapipe needs (it ends any shader
loop, counting all loops of one thread together, after ~65,535 iterations):
step 2 runs ~N + BLOCK K iterations a thread, step 3 chunk / BLOCK, step 1
the N-unit scan plus the insertion shifts (the limit there, as for the
online kernel's parallel mode).

Martinetz, Berkovich & Schulten (1993), IEEE Trans. Neural Netw. 4, 558-569.
Cottrell, Hammer, Hasenfuss & Villmann (2006), Neural Networks 19, 762-771.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import numpy as np
import taichi as ti

from .blocks import make_blocks
from .select import insert_ranked, max_ranks

BLOCK = 64  # samples per block sum (step 2): the partial table is chunk/BLOCK * N * (D+1)


@lru_cache(maxsize=32)
def _batch_kernel(n_units: int, dim: int):
    # K is a run-time argument (the length of h): one compiled kernel per (N, D)
    # serves every lambda of an annealing schedule
    N, D = n_units, dim
    ops = make_blocks((0.0,) * D)

    @ti.kernel
    def chunk_sums(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   m0: ti.i32, rows: ti.i32,
                   h: ti.types.ndarray(dtype=ti.f32, ndim=1),
                   cand_dist: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   cand_unit: ti.types.ndarray(dtype=ti.i32, ndim=2),
                   part: ti.types.ndarray(dtype=ti.f32, ndim=3),
                   sums: ti.types.ndarray(dtype=ti.f32, ndim=2)):
        """sums[i] = (sum_m h(k_im) v_m, sum_m h(k_im)) over samples m0 .. m0 + rows - 1."""
        k = h.shape[0]
        # Taichi runs a kernel's top-level loops one after another, each
        # finished before the next starts: the three steps of the module docstring.
        for t in range(rows):  # 1. parallel over samples; row t of the scratch is sample m0 + t's
            v = ops.stimulus(x, m0 + t, D)
            n = 0
            kth = ti.math.inf  # the k-th distance so far, in a register: most units fail this test
            for i in range(N):
                d = ops.sq_dist(v, w, i)
                if n < k or d < kth:
                    n = insert_ranked(cand_dist, cand_unit, t, n, k, d, i)
                    if n == k:
                        kth = cand_dist[t, k - 1]
        for b in range((rows + BLOCK - 1) // BLOCK):  # 2. parallel over blocks; part[b] is b's
            for i in range(N):
                for c in ti.static(range(D + 1)):
                    part[b, i, c] = 0.0
            for t in range(b * BLOCK, ti.min(b * BLOCK + BLOCK, rows)):
                for r in range(k):  # k <= N, so every row holds exactly k ranked units
                    j = cand_unit[t, r]
                    # plain read-add-write, not `+=`: Taichi makes `+=` on an ndarray
                    # an atomic, needless here (one writer) and slower
                    for c in ti.static(range(D)):
                        part[b, j, c] = part[b, j, c] + h[r] * x[m0 + t, c]
                    part[b, j, D] = part[b, j, D] + h[r]
        for i, c in ti.ndrange(N, D + 1):  # 3. parallel over (unit, component), blocks in order
            s = 0.0
            for b in range((rows + BLOCK - 1) // BLOCK):
                s += part[b, i, c]  # s is a local: no atomic
            sums[i, c] = s

    return chunk_sums


def batch_neural_gas_epoch(w: np.ndarray, x: np.ndarray, lam: float, tol: float = 1e-4,
                           chunk: int = 8192) -> np.ndarray:
    """One epoch of batch neural gas (module docstring) on the (N, D) weights ``w``.

    ``x`` (M, D) all samples, processed ``chunk`` at a time; ``tol`` sets the
    rank cut-off as :func:`.select.ranks_needed`.  Units that no sample ranks
    within the cut-off keep their weights.  Returns the new (N, D) float32
    weights, bit for bit the same for the same inputs on the same backend
    (whatever the number of CPU threads).
    """
    w = np.ascontiguousarray(w, np.float32)
    x = np.ascontiguousarray(x, np.float32)
    n_units, dim = w.shape
    if x.shape[0] == 0:
        return w.copy()
    k = max_ranks(lam, tol, n_units)
    kern = _batch_kernel(n_units, dim)
    # h(k) for the ranks kept, rounded once from float64: no float32 exp on the device
    h = np.exp(-np.arange(k) / float(lam)).astype(np.float32)
    rows = min(chunk, x.shape[0])
    arrays = _on_device(w=w, x=x, h=h, cand_dist=((rows, k), np.float32),
                        cand_unit=((rows, k), np.int32),
                        part=(((rows + BLOCK - 1) // BLOCK, n_units, dim + 1), np.float32),
                        sums=((n_units, dim + 1), np.float32))
    # the chunks in order, in float64: exact enough, and the same order every run
    sums64 = np.zeros((n_units, dim + 1))
    for m0 in range(0, x.shape[0], rows):
        kern(arrays["w"], arrays["x"], m0, min(rows, x.shape[0] - m0), arrays["h"],
             arrays["cand_dist"], arrays["cand_unit"], arrays["part"], arrays["sums"])
        sums = arrays["sums"]
        sums64 += sums if isinstance(sums, np.ndarray) else sums.to_numpy()
    out = w.astype(np.float64)
    den = sums64[:, dim]
    ok = den > 0
    out[ok] = sums64[ok, :dim] / den[ok, None]
    return out.astype(np.float32)


def _on_device(**spec) -> dict:
    """The kernel's arrays: numpy arrays as given, or (shape, dtype) for scratch.

    On the CPU backend Taichi reads numpy arrays in place, so they are passed
    as they are.  On a GPU backend a numpy argument is copied to the device
    and back at every call; there they become device-resident ti.ndarrays
    (the data goes up once per epoch, and only the sums come back).
    """
    cpu = ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)
    out = {}
    for name, a in spec.items():
        data, (shape, dtype) = (a, (a.shape, a.dtype)) if isinstance(a, np.ndarray) else (None, a)
        if cpu:  # scratch uninitialised: each kernel step writes it before reading
            out[name] = data if data is not None else np.empty(shape, dtype)
        else:
            out[name] = ti.ndarray(ti.i32 if dtype == np.int32 else ti.f32, shape)
            if data is not None:
                out[name].from_numpy(data)
    return out


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(_batch_kernel.cache_clear)
