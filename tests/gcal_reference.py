"""An independent numpy GCAL iteration (float64), for checking the Taichi kernels.

Written from the equations of Stevens, Law, Antolík & Bednar (2013) as
cortexsim.kernels.gcal states them, with whole-sheet array operations
(a padded image shifted once per offset) instead of per-unit loops.
"""

from __future__ import annotations

import numpy as np


def _shift_sum(src: np.ndarray, rows: np.ndarray, cols: np.ndarray, dy, dx, w) -> np.ndarray:
    """out[a, b] = sum_p w[..., p] src[rows[a] + dy[p], cols[b] + dx[p]] (src indices in range)."""
    out = 0.0
    for p in range(len(dy)):
        patch = src[np.ix_(rows + dy[p], cols + dx[p])]
        out = out + (w[p] if np.ndim(w) == 1 else w[..., p]) * patch
    return out


def _lateral(act: np.ndarray, w: np.ndarray, dy, dx) -> np.ndarray:
    """sum_p w[j, p] act[r + dy, c + dx] with zero outside the sheet; act (n, n), w (n*n, P)."""
    n = act.shape[0]
    pad = int(max(np.abs(dy).max(), np.abs(dx).max()))
    a = np.pad(act, pad)
    idx = np.arange(n) + pad
    out = np.zeros((n, n))
    wr = w.reshape(n, n, -1)
    for p in range(len(dy)):
        out += wr[..., p] * a[np.ix_(idx + dy[p], idx + dx[p])]
    return out


def lgn_reference(geom, p, image: np.ndarray, dog: np.ndarray, gcw: np.ndarray):
    rows = geom.lgn_to_retina.astype(int)
    f = geom.lgn_field
    aff = p.lgn_strength * _shift_sum(image.astype(np.float64), rows, rows, f.dy, f.dx, dog.astype(np.float64))
    if not p.gain_control:
        return np.maximum(aff, 0), np.maximum(-aff, 0)
    on1, off1 = np.maximum(aff / p.gc_k, 0), np.maximum(-aff / p.gc_k, 0)
    g = geom.gc_field
    w = np.broadcast_to(gcw.astype(np.float64), (geom.n_lgn ** 2, g.size))
    g_on = _lateral(on1, w, g.dy, g.dx)
    g_off = _lateral(off1, w, g.dy, g.dx)
    return np.maximum(aff / (p.gc_k + p.gc_strength * g_on), 0), np.maximum(-aff / (p.gc_k + p.gc_strength * g_off), 0)


def iteration_reference(geom, p, image, dog, gcw, state: dict, learn: bool = True):
    """One iteration: returns (final V1 activity (n, n), new state dict)."""
    n = geom.n_v1
    st = {k: np.asarray(v, np.float64).copy() for k, v in state.items()}
    on, off = lgn_reference(geom, p, image, dog, gcw)
    rows = geom.v1_to_lgn.astype(int)
    a = geom.aff_field
    w_aff = st["w_aff"].reshape(n, n, 2, -1)
    aff_in = p.aff_strength * (_shift_sum(on, rows, rows, a.dy, a.dx, w_aff[:, :, 0, :])
                               + _shift_sum(off, rows, rows, a.dy, a.dx, w_aff[:, :, 1, :]))
    theta = st["theta"].reshape(n, n)
    act = np.zeros((n, n))
    e, i = geom.exc_field, geom.inh_field
    for _ in range(p.n_settle):
        lat = (p.exc_strength * _lateral(act, st["w_exc"], e.dy, e.dx)
               - p.inh_strength * _lateral(act, st["w_inh"], i.dy, i.dx))
        act = np.maximum(aff_in + lat - theta, 0)
    if not learn:
        return act, st
    lam = p.lam if p.homeostasis else 0.0
    st["avg"] = p.beta * st["avg"] + (1 - p.beta) * act.ravel()
    st["theta"] = st["theta"] + lam * (st["avg"] - p.mu)
    # Hebbian + joint L1 normalisation of the afferent fields
    pre_on = np.stack([on[np.ix_(rows + a.dy[q], rows + a.dx[q])] for q in range(a.size)], -1)
    pre_off = np.stack([off[np.ix_(rows + a.dy[q], rows + a.dx[q])] for q in range(a.size)], -1)
    rate = p.aff_lr / a.size
    w_new = w_aff + rate * act[..., None, None] * np.stack([pre_on, pre_off], axis=2)
    w_new /= w_new.sum(axis=(2, 3), keepdims=True)
    st["w_aff"] = w_new.reshape(n * n, 2, -1)
    # inhibitory fields: rate over the size of the field template (cut fields too, as Topographica)
    pad = int(np.abs(i.dy).max())
    ap = np.pad(act, pad)
    idx = np.arange(n) + pad
    pre = np.stack([ap[np.ix_(idx + i.dy[q], idx + i.dx[q])] for q in range(i.size)], -1).reshape(n * n, -1)
    inside = np.stack([np.pad(np.ones((n, n)), pad)[np.ix_(idx + i.dy[q], idx + i.dx[q])]
                       for q in range(i.size)], -1).reshape(n * n, -1)
    rate_i = np.full(inside.shape[0], p.inh_lr / inside.shape[1])   # over the field template's size
    w_i = st["w_inh"] + (rate_i * act.ravel())[:, None] * pre * inside
    active = act.ravel() > 0
    w_i[active] /= w_i[active].sum(axis=1, keepdims=True)
    st["w_inh"] = w_i
    return act, st
