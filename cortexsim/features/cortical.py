"""The cortical feature space of Obermayer, Blasdel & Schulten (1992).

A stimulus is v = (x, y, q cos 2phi, q sin 2phi, z): retinal position (x, y),
orientation phi uniform in [0, pi) with specificity q, and ocular dominance z.
The factor 2 makes phi and phi + pi the same stimulus (an orientation, not a
direction).  On a torus sheet x and y are periodic with the retina's extent.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..errors import ConfigError


class CorticalFeatures:
    """Draws (x, y, q cos2phi, q sin2phi, z) stimuli.

    Parameters
    ----------
    extent : (Lx, Ly) of the retina (same units as the features; the presets
        use lattice units, so that Lx equals the sheet width).
    periodic : x and y wrap around (period Lx, Ly).
    q : orientation specificity: a number (fixed) or (q_min, q_max) (uniform).
    z : ocular dominance amplitude z0.
    z_mode : ``"binary"`` (z = +-z0, each eye half the time) or ``"uniform"``
        (z uniform in [-z0, z0]).
    """

    def __init__(self, extent: tuple[float, float] = (1.0, 1.0), periodic: bool = True,
                 q: float | tuple[float, float] = 0.1, z: float = 0.1,
                 z_mode: Literal["binary", "uniform"] = "binary"):
        lx, ly = (float(extent[0]), float(extent[1]))
        if not (lx > 0 and ly > 0 and np.isfinite(lx) and np.isfinite(ly)):
            raise ConfigError("features.extent", f"must be two positive numbers, got {extent!r}")
        if isinstance(q, (tuple, list)):
            if len(q) != 2 or not (0 <= q[0] <= q[1]):
                raise ConfigError("features.q", f"must be a number >= 0 or [q_min, q_max] with 0 <= q_min <= q_max, got {q!r}")
            self.q_range = (float(q[0]), float(q[1]))
        else:
            if not (q >= 0 and np.isfinite(q)):
                raise ConfigError("features.q", f"must be >= 0, got {q!r}")
            self.q_range = (float(q), float(q))
        if not (z >= 0 and np.isfinite(z)):
            raise ConfigError("features.z", f"must be >= 0, got {z!r}")
        if z_mode not in ("binary", "uniform"):
            raise ConfigError("features.z_mode", f"must be 'binary' or 'uniform', got {z_mode!r}")
        self.extent = (lx, ly)
        self.periodic = bool(periodic)
        self.z0 = float(z)
        self.z_mode = z_mode
        self.dim = 5
        self.periods = (lx, ly, None, None, None) if periodic else None

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        lx, ly = self.extent
        out = np.empty((n, 5), dtype=np.float32)
        out[:, 0] = rng.uniform(0.0, lx, n)
        out[:, 1] = rng.uniform(0.0, ly, n)
        phi = rng.uniform(0.0, np.pi, n)
        q = rng.uniform(*self.q_range, n) if self.q_range[0] != self.q_range[1] else self.q_range[0]
        out[:, 2] = q * np.cos(2 * phi)
        out[:, 3] = q * np.sin(2 * phi)
        if self.z_mode == "binary":
            out[:, 4] = self.z0 * rng.choice(np.array([-1.0, 1.0]), n)
        else:
            out[:, 4] = rng.uniform(-self.z0, self.z0, n)
        return out

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        qm = self.q_range[1]
        lo = np.array([0.0, 0.0, -qm, -qm, -self.z0], np.float32)
        hi = np.array([self.extent[0], self.extent[1], qm, qm, self.z0], np.float32)
        return lo, hi
