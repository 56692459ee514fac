"""Plain numpy implementations of the learning rules, written independently of
the Taichi kernels, straight from the equations, for the tests to compare with."""

from __future__ import annotations

import numpy as np


def periodic_diff(a, b, periods):
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    if periods is None:
        return d
    for k, p in enumerate(periods):
        if p:
            d[..., k] = d[..., k] - p * np.round(d[..., k] / p)
    return d


def bmu(w, v, periods=None, n_match=None):
    """The winner of eq. [1] over the first n_match dimensions (all if None)."""
    m = w.shape[1] if n_match is None else n_match
    per = None if periods is None else periods[:m]
    d2 = (periodic_diff(v[None, :m], w[:, :m], per) ** 2).sum(axis=1)
    return int(np.argmin(d2))


def lattice_d2(shape, s, torus):
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W]
    sy, sx = divmod(s, W)
    dy = np.abs(yy - sy)
    dx = np.abs(xx - sx)
    if torus:
        dy = np.minimum(dy, H - dy)
        dx = np.minimum(dx, W - dx)
    return (dx ** 2 + dy ** 2).reshape(-1).astype(np.float64)


def kohonen_step(w, v, shape, sigma, eps, torus, periods=None, truncate=np.inf, n_match=None):
    """One step of Schulten & Zeller eq. [7] with the Gaussian of eq. [9]; w is (H*W, D).

    The winner comes from the first n_match dimensions (all if None); every
    dimension moves.  Returns the new w and the winner."""
    w = np.asarray(w, np.float64).copy()
    s = bmu(w, v, periods, n_match)
    d2 = lattice_d2(shape, s, torus)
    h = np.exp(-d2 / (2 * sigma ** 2))
    h[d2 > (truncate * sigma) ** 2] = 0.0
    w += eps * h[:, None] * periodic_diff(v[None, :], w, periods)
    if periods is not None:
        for k, p in enumerate(periods):
            if p:
                w[:, k] = np.mod(w[:, k], p)
    return w, s


def elastic_net_step(w, v, shape, K, alpha, beta, torus):
    """One online elastic-net step (Durbin & Willshaw 1987) on the (H*W, D) weights w:
    p_j = exp(-|v - w_j|^2 / 2K^2) / sum_k (...), the soft assignment, and
    dw_j = alpha [p_j (v - w_j) + beta K (laplacian w)_j] over the 4 lattice neighbours."""
    H, W = shape
    w = np.asarray(w, np.float64)
    d = ((v[None, :] - w) ** 2).sum(1)
    a = np.exp(-(d - d.min()) / (2 * K * K))
    p = a / a.sum()
    g = w.reshape(H, W, -1)
    if torus:
        lap = (np.roll(g, 1, 0) + np.roll(g, -1, 0) + np.roll(g, 1, 1) + np.roll(g, -1, 1) - 4 * g)
    else:
        lap = np.zeros_like(g)
        lap[1:] += g[:-1] - g[1:]
        lap[:-1] += g[1:] - g[:-1]
        lap[:, 1:] += g[:, :-1] - g[:, 1:]
        lap[:, :-1] += g[:, 1:] - g[:, :-1]
    return w + alpha * (p[:, None] * (v[None, :] - w) + beta * K * lap.reshape(H * W, -1))


def rank_cutoff(lam, tol, n):
    """K = min(n, max(2, floor(lambda ln(1/tol)) + 1)): ranks k >= K have exp(-k/lambda) < tol."""
    return int(min(n, max(min(2, n), np.floor(lam * np.log(1.0 / tol)) + 1)))


def neural_gas_chl(w, x, lam, eps, life, tol):
    """Online neural gas with the competitive Hebbian rule (Martinetz & Schulten 1994).

    Full stable argsort, Delta w_i = eps exp(-k_i/lam) (v - w_i) for the ranks
    k_i < K (rank_cutoff); CHL: join the two nearest, age the winner's edges,
    drop those older than life.  Returns the weights and the edge ages (-1: no edge)."""
    w = np.asarray(w, np.float64).copy()
    n = w.shape[0]
    age = np.full((n, n), -1)  # -1: no edge
    for t in range(len(x)):
        order = np.argsort(((x[t] - w) ** 2).sum(1), kind="stable")
        k = np.arange(n)
        h = eps[t] * np.exp(-k / lam[t])
        h[k >= rank_cutoff(lam[t], tol, n)] = 0.0
        i0, i1 = order[0], order[1]
        w[order] += h[:, None] * (x[t] - w[order])
        age[i0, i1] = age[i1, i0] = 0
        has = age[i0] >= 0
        age[i0, has] += 1
        age[has, i0] = age[i0, has]
        old = has & (age[i0] > life[t])
        age[i0, old] = age[old, i0] = -1
    return w, age


def neural_gas_one_step(w, v, lam, eps, tol):
    """One neural-gas step from w (float32 arithmetic, as the kernel's): the K nearest in
    numpy's stable order move by eps exp(-k/lam) (v - w)."""
    dist = ((v - np.asarray(w, np.float64)) ** 2).sum(1)
    order = np.argsort(dist, kind="stable")
    K = rank_cutoff(lam, tol, len(w))
    h = np.zeros(len(w))
    h[order[:K]] = eps * np.exp(-np.arange(K) / lam)
    return w + h[:, None].astype(np.float32) * (v - w)


def batch_neural_gas_epoch(w, x, lam, tol):
    """Batch neural gas (Cottrell et al. 2006): w_i = sum_m h(k_im) v_m / sum_m h(k_im),
    h(k) = exp(-k/lam) for ranks k < K, 0 beyond."""
    d = ((x[:, None] - w[None]) ** 2).sum(2)
    ranks = np.argsort(np.argsort(d, axis=1, kind="stable"), axis=1)
    h = np.exp(-ranks / lam) * (ranks < rank_cutoff(lam, tol, len(w)))
    return (h.T @ x) / h.sum(0)[:, None]
