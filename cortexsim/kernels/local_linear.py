"""Online training of local linear maps on a neural gas (Martinetz, Berkovich & Schulten 1993).

Each unit i has a prototype w_i (D), an output theta_i (M) and a Jacobian A_i
(M x D); the map's answer near w_i is theta_i + A_i (v - w_i) (Schulten &
Zeller eq. [2]).  One step for the training pair (v, y):

1. rank the units by distance to v (k_i = 0 for the nearest; the neural
   gas's K(t) nearest, :func:`cortexsim.kernels.select.make_k_nearest`);
2. for every ranked unit with h_i = exp(-k_i / lambda_c(t)) >= ``H_CUTOFF``
   (the neural gas's soft-max rank weighting applied to the outputs),
   with dx = v - w_i and e = y - theta_i - A_i dx:

       theta_i <- theta_i + eps_theta h_i e
       A_i     <- A_i + eps_A h_i (1 - eps_theta h_i) e dx^T / n(dx)

   (the second line corrects the error that remains after the first), with
   n(dx) = |dx|^2 + delta for the normalised rule (``normalise``; LocalLinearMap's,
   scale-free) or n = 1 + delta, the 1993 paper's gradient descent on
   sum_i h_i (y - theta_i - A_i dx)^2;
3. the neural gas step of the K_w(t) nearest, w_i <- w_i + eps(t) exp(-k_i /
   lambda(t)) (v - w_i), each theta_i shifted by A_i dw_i so that the local map
   stays where it was (``eps = 0``: fixed prototypes, e.g. from k-means).

Serial mode only: one thread runs a whole chunk of steps (exact online learning;
see docs/architecture.md).  ``tests/test_ng_regressor.py`` compares it with the
numpy version of the same step, :func:`cortexsim.models.local_maps.local_map_step`.

Per-step arrays: ``schedule`` (T, 6) float32: 1/lambda_c, eps_theta, eps_A,
1/lambda, eps, delta; ``ranks`` (T, 2) int32: K (units ranked), K_w (units moved).
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import taichi as ti

from .blocks import make_blocks
from .select import make_k_nearest

H_CUTOFF = 1e-4  # cooperation weights below this count as zero (LocalLinearMap's cut-off)


class LocalLinearKernel:
    """Compiled training of N local linear maps, D inputs, M outputs; use :func:`make_local_linear_kernel`.

    ``select``: the K-nearest path of :func:`cortexsim.kernels.select.make_k_nearest`.
    """

    def __init__(self, n_units: int, dim: int, out_dim: int, normalise: bool, select: str = "auto"):
        N, D, M = n_units, dim, out_dim
        self.n_units, self.dim, self.out_dim, self.normalise = N, D, M, normalise
        ops = make_blocks(tuple([0.0] * D))
        k_nearest = make_k_nearest(N, ops, select)

        @ti.kernel
        def train(w: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  theta: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  jac: ti.types.ndarray(dtype=ti.f32, ndim=3),
                  x: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  y: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  schedule: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  ranks: ti.types.ndarray(dtype=ti.i32, ndim=2),
                  cand_dist: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  cand_unit: ti.types.ndarray(dtype=ti.i32, ndim=2),
                  t0: ti.i32, t1: ti.i32):
            ti.loop_config(serialize=True)
            for t in range(t0, t1):
                v = ops.stimulus(x, t, D)
                target = ti.Vector([y[t, m] for m in ti.static(range(M))])
                n = k_nearest(w, v, cand_dist, cand_unit, ranks[t, 0])
                inv_lc = schedule[t, 0]
                eps_t = schedule[t, 1]
                eps_a = schedule[t, 2]
                delta = schedule[t, 5]
                for r in range(n):
                    h = ti.exp(-ti.cast(r, ti.f32) * inv_lc)
                    if h >= H_CUTOFF:
                        i = cand_unit[0, r]
                        dx = ti.Vector([v[d] - w[i, d] for d in ti.static(range(D))])
                        norm = delta
                        if ti.static(normalise):
                            norm += dx.dot(dx)
                        else:
                            norm += 1.0
                        a_step = 0.0
                        if norm > 0.0:
                            a_step = eps_a * h * (1.0 - eps_t * h) / norm
                        for m in ti.static(range(M)):
                            pred = theta[i, m]
                            for d in ti.static(range(D)):
                                pred += jac[i, m, d] * dx[d]
                            e = target[m] - pred
                            theta[i, m] += eps_t * h * e
                            for d in ti.static(range(D)):
                                jac[i, m, d] += a_step * e * dx[d]
                inv_lam = schedule[t, 3]
                eps = schedule[t, 4]
                n_move = ti.min(n, ranks[t, 1])
                for r in range(n_move):
                    i = cand_unit[0, r]
                    c = eps * ti.exp(-ti.cast(r, ti.f32) * inv_lam)
                    dw = ti.Vector([c * (v[d] - w[i, d]) for d in ti.static(range(D))])
                    for d in ti.static(range(D)):
                        w[i, d] += dw[d]
                    for m in ti.static(range(M)):
                        shift = 0.0
                        for d in ti.static(range(D)):
                            shift += jac[i, m, d] * dw[d]
                        theta[i, m] += shift

        self._train = train

    def train(self, w, theta, jac, x, y, schedule, ranks, t0: int, t1: int) -> None:
        """Steps t0 <= t < t1 on the Taichi ndarrays w (N, D), theta (N, M), jac (N, M, D)
        (x (T, D), y (T, M) and the per-step arrays of the module docstring)."""
        if t1 <= t0:
            return
        # the scratch rows of select.make_k_nearest; allocated per call (a re-initialised
        # Taichi invalidates ndarrays, this cached object outlives it)
        cand_dist = ti.ndarray(ti.f32, shape=(2, self.n_units))
        cand_unit = ti.ndarray(ti.i32, shape=(3, self.n_units + 1))
        self._train(w, theta, jac, x, y, schedule, ranks, cand_dist, cand_unit, t0, t1)


#: up to this many units the K nearest are found by insertion alone: the partial quicksort
#: gains little there, and leaving it out halves the compile time (measured: 30 s vs 71 s
#: for N = 19 on 2 busy cores)
INSERT_ONLY_UNITS = 256


@lru_cache(maxsize=32)
def make_local_linear_kernel(n_units: int, dim: int, out_dim: int, normalise: bool) -> LocalLinearKernel:
    """A cached :class:`LocalLinearKernel` for this structure (compiled on first use)."""
    if n_units < 1 or dim < 1 or out_dim < 1:
        raise ValueError("n_units, dim and out_dim must be >= 1")
    select = "insert" if n_units <= INSERT_ONLY_UNITS else "auto"
    return LocalLinearKernel(n_units, dim, out_dim, bool(normalise), select)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(make_local_linear_kernel.cache_clear)
