"""Numpy arrays onto the current Taichi backend, for the kernel tests that drive kernels directly."""

from __future__ import annotations

import numpy as np


def device_array(a: np.ndarray, dtype=None):
    """A Taichi ndarray of ``a``'s shape holding ``a`` (float32 unless ``dtype`` says otherwise)."""
    import taichi as ti

    z = ti.ndarray(dtype or ti.f32, shape=a.shape)
    z.from_numpy(a)
    return z


def run_kernel(kernel, w0: np.ndarray, x: np.ndarray, sigma: np.ndarray, eps: np.ndarray, chunks):
    """Train an online-SOM kernel (``kernel.train(w, x, sigma, eps, winners, t0, t1)``) from the
    weights w0 over the launches ``chunks`` [(t0, t1), ...]; the final weights and the winners."""
    import taichi as ti

    w = device_array(w0)
    win = ti.ndarray(ti.i32, shape=(x.shape[0],))
    xs, ss, es = device_array(x), device_array(sigma), device_array(eps)
    for t0, t1 in chunks:
        kernel.train(w, xs, ss, es, win, t0, t1)
    return w.to_numpy(), win.to_numpy()
