"""Weighted least-squares refinement of local linear maps after online training.

For each unit s, with soft-max rank weights g_sn = exp(-rank_s(x_n) / lambda_c)
over the training rows (the final cooperation range of the online rule, so
that lambda_c -> 0 gives each unit its own Voronoi cell), minimise

    sum_n g_sn |y_n - theta_s - A_s (x_n - w_s)|^2 + alpha_s |A_s - A_s^online|_F^2,
    alpha_s = ridge * (sum_n g_sn) * mean_n |x_n - mean(x)|^2,

the weighted error that the online rule of Martinetz, Berkovich & Schulten
(1993) descends by gradient steps, solved exactly.  The ridge pulls A_s toward
the online rule's answer (so a unit with fewer than D + 1 rows in its cell
stays solvable, and an exactly linear target stays exact); theta_s is not
penalised.  Units with no weight keep their online values.
"""

from __future__ import annotations

import numpy as np

from ..kernels.local_linear import H_CUTOFF
from ..kernels.select import ranks_needed

ROWS_PER_BLOCK = 2048


def nearest_units(centers: np.ndarray, x: np.ndarray, k: int) -> np.ndarray:
    """(n, k) indices of the k units nearest to each row of x, nearest first (ties by index)."""
    out = np.empty((x.shape[0], k), np.int64)
    c2 = np.sum(centers ** 2, axis=1)
    for a in range(0, x.shape[0], ROWS_PER_BLOCK):
        xb = x[a:a + ROWS_PER_BLOCK]
        d = c2[None, :] - 2.0 * xb @ centers.T  # |x|^2 is the same for every unit of a row
        if k < centers.shape[0]:
            part = np.argpartition(d, k - 1, axis=1)[:, :k]
        else:
            part = np.broadcast_to(np.arange(centers.shape[0]), d.shape)
        dp = np.take_along_axis(d, part, axis=1)
        order = np.lexsort((part, dp))  # by distance, then index
        out[a:a + ROWS_PER_BLOCK] = np.take_along_axis(part, order, axis=1)
    return out


def refine_local_maps(centers: np.ndarray, theta: np.ndarray, jac: np.ndarray, x: np.ndarray, y: np.ndarray,
                      coop_range: float, ridge: float) -> tuple[np.ndarray, np.ndarray]:
    """(theta, jac) solving the module docstring's weighted least squares (float64 copies)."""
    n_units, d = centers.shape
    k = int(ranks_needed([coop_range], 1e-4, n_units)[0]) if coop_range > 0 else 1
    idx = nearest_units(centers, x, k)
    g = np.exp(-np.arange(k) / coop_range)
    g[g < H_CUTOFF] = 0.0
    g[0] = 1.0
    # Normal equations of z = (1, x - w_s): G_s = sum g z z^T, B_s = sum g z y^T.
    gram = np.zeros((n_units, d + 1, d + 1))
    rhs = np.zeros((n_units, d + 1, y.shape[1]))
    for r in range(k):
        if g[r] == 0.0:
            continue
        units = idx[:, r]
        z = np.concatenate([np.ones((x.shape[0], 1)), x - centers[units]], axis=1)
        np.add.at(gram, units, g[r] * z[:, :, None] * z[:, None, :])
        np.add.at(rhs, units, g[r] * z[:, :, None] * y[:, None, :])
    spread = float(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1)))
    weight = gram[:, 0, 0]
    theta, jac = np.array(theta, np.float64), np.array(jac, np.float64)
    for s in np.nonzero(weight > 0)[0]:
        a = gram[s].copy()
        b = rhs[s].copy()
        alpha = max(ridge * weight[s] * spread, 1e-12)
        a[1:, 1:] += np.eye(d) * alpha
        b[1:] += alpha * jac[s].T             # the pull toward the online A_s
        sol = np.linalg.solve(a, b)           # (D + 1, M)
        theta[s] = sol[0]
        jac[s] = sol[1:].T
    return theta, jac
