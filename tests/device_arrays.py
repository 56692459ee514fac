"""Numpy arrays onto the current Taichi backend, for the kernel tests that drive kernels directly."""

from __future__ import annotations

import numpy as np


def device_array(a: np.ndarray, dtype=None):
    """A Taichi ndarray of ``a``'s shape holding ``a`` (float32 unless ``dtype`` says otherwise)."""
    import taichi as ti

    z = ti.ndarray(dtype or ti.f32, shape=a.shape)
    z.from_numpy(a)
    return z
