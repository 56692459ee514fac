"""The learning rules of local linear maps, in numpy: one implementation for every estimator.

A unit i holds a prototype w_i, an output theta_i (M) and a Jacobian A_i (M x D);
near w_i the map is linear, y(x) ~= theta_i + A_i (x - w_i) (Schulten & Zeller
eqs. [2], [3]).  Its rules, for units k with cooperation weights h_k:

    theta_k <- theta_k + eps_theta h_k (y0 - theta_k - A_k (x0 - w_k))                 (Widrow-Hoff)
    A_k     <- A_k + eps_A h_k (dy - A_k dx) dx^T / n(dx)                                (Widrow-Hoff)

with n(dx) = |dx|^2 (normalised; + delta) or 1 (+ delta: the gradient rule of
Martinetz, Berkovich & Schulten 1993), and, when a prototype moves by dw,
theta_k <- theta_k + A_k dw (the local map stays where it was).  The weights are
the neural gas's soft-max of the rank, h_k = exp(-k / lambda_c), zero below
``H_CUTOFF`` (:func:`rank_weights`).

:class:`cortexsim.models.local_linear.LocalLinearMap` (the robot's controller) learns
with these functions trial by trial; :func:`local_map_step` is one whole training step
of a regressor (rank, outputs, Jacobians, neural gas move), the numpy twin of the Taichi
kernel :mod:`cortexsim.kernels.local_linear` that
:class:`cortexsim.models.ng_regressor.NeuralGasRegressor` and ``LocalLinearMap.fit`` run.
"""

from __future__ import annotations

import numpy as np

from ..kernels.local_linear import H_CUTOFF
from ..kernels.select import ranks_needed

__all__ = ["H_CUTOFF", "rank_weights", "local_predictions", "correct_outputs", "correct_jacobians",
           "shift_outputs", "local_map_step"]


def rank_weights(centers: np.ndarray, x: np.ndarray, coop_range: float) -> np.ndarray:
    """h_k = exp(-rank_k / lambda_c) for every unit (rank 0 the nearest to x; ties by index), 0 below
    ``H_CUTOFF``."""
    d = np.sum((centers - x) ** 2, axis=1)
    rank = np.empty(centers.shape[0])
    rank[np.argsort(d, kind="stable")] = np.arange(centers.shape[0])
    h = np.exp(-rank / coop_range)
    h[h < H_CUTOFF] = 0.0
    return h


def local_predictions(theta: np.ndarray, jac: np.ndarray, centers: np.ndarray, units: np.ndarray,
                      x: np.ndarray) -> np.ndarray:
    """theta_k + A_k (x - w_k) for the units k, (K, M); ``x`` one point (D,) or one per unit (K, D)."""
    return theta[units] + np.einsum("kmd,kd->km", jac[units], x - centers[units])


def correct_outputs(theta: np.ndarray, jac: np.ndarray, centers: np.ndarray, units: np.ndarray,
                    h: np.ndarray, x0: np.ndarray, y0: np.ndarray, eps: float) -> None:
    """theta_k += eps h_k (y0 - theta_k - A_k (x0 - w_k)) for the units k (in place)."""
    err = y0 - local_predictions(theta, jac, centers, units, x0)
    theta[units] += (eps * h)[:, None] * err


def correct_jacobians(jac: np.ndarray, units: np.ndarray, h: np.ndarray, dx: np.ndarray, err: np.ndarray,
                      eps: float, normalise: bool = True, delta: float = 0.0) -> None:
    """A_k += eps h_k err_k dx_k^T / n(dx_k) (in place); ``dx`` (D,) or (K, D), ``err`` (K, M).

    Units with n(dx) = 0 (a normalised step at dx = 0) are left alone.
    """
    dx = np.broadcast_to(dx, (len(units), jac.shape[2]))
    norm = (np.einsum("kd,kd->k", dx, dx) if normalise else np.ones(len(units))) + delta
    ok = norm > 0
    step = eps * h[ok] / norm[ok]
    jac[units[ok]] += step[:, None, None] * err[ok][:, :, None] * dx[ok][:, None, :]


def shift_outputs(theta: np.ndarray, jac: np.ndarray, moved: np.ndarray) -> None:
    """theta_k += A_k dw_k for prototypes that moved by ``moved`` = dw (N, D) (in place)."""
    theta += np.einsum("kmd,kd->km", jac, moved)


def local_map_step(w: np.ndarray, theta: np.ndarray, jac: np.ndarray, x: np.ndarray, y: np.ndarray,
                   coop_range: float, eps_theta: float, eps_jacobian: float, lam: float, eps: float,
                   n_moved: int, normalise: bool = True, delta: float = 0.0) -> None:
    """One training step for the pair (x, y), in place (the rules of :mod:`cortexsim.kernels.local_linear`):
    outputs, then Jacobians on the error that remains, for the units with h_k > 0; then the neural gas
    step w_k += eps exp(-rank_k / lambda) (x - w_k) of the ``n_moved`` nearest, outputs shifted along.

    Only the units that learn are ranked: a partial selection (``argpartition``) of the K nearest,
    then their order by (distance, index), as the kernel's selection does."""
    n = w.shape[0]
    d = np.sum((w - x) ** 2, axis=1)
    k = max(int(ranks_needed([coop_range], 1e-4, n)[0]), n_moved if eps > 0 else 0)
    near = np.argpartition(d, k - 1)[:k] if k < n else np.arange(n)
    near = near[np.lexsort((near, d[near]))]
    h = np.exp(-np.arange(k) / coop_range)
    learns = h >= H_CUTOFF
    units, hk = near[learns], h[learns]
    correct_outputs(theta, jac, w, units, hk, x, y, eps_theta)
    err = y - local_predictions(theta, jac, w, units, x)
    correct_jacobians(jac, units, hk, x - w[units], err, eps_jacobian, normalise, delta)
    if eps > 0 and n_moved > 0:
        moved = near[:n_moved]
        dw = np.zeros_like(w)
        dw[moved] = (eps * np.exp(-np.arange(n_moved) / lam))[:, None] * (x - w[moved])
        w += dw
        shift_outputs(theta, jac, dw)
