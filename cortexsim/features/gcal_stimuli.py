"""GCAL's training images: elongated Gaussians at random positions and orientations
(Stevens, Law, Antolík & Bednar 2013, Methods; Topographica's imagen.Gaussian).

Each image is the brightest of ``n_patterns`` Gaussians at each point,

    Psi(x, y) = c max_k exp(-u_k^2 / 2 sigma_x^2 - v_k^2 / 2 sigma_y^2),
    sigma_y = size / 2,  sigma_x = aspect_ratio * sigma_y,

with (u_k, v_k) the position relative to the k-th centre rotated by its
orientation, centres uniform in [-b, b]^2, orientations uniform in [0, pi),
and c the contrast (Topographica's scale = contrast / 100).  The maximum, not the
sum, is how the paper's model combines them (models/stevens.jn13/gcal.ty composes
the Gaussians with imagen's Composite, whose operator is numpy.maximum), so
where two patterns cross no point is brighter than c.
"""

from __future__ import annotations

import numpy as np

from ..validation import check_int, check_number


class ElongatedGaussians:
    """A stimulus source for GCAL: ``sample`` draws pattern parameters, ``render`` the retina images."""

    def __init__(self, n_patterns: int = 2, size: float = 0.088388, aspect_ratio: float = 4.66667,
                 contrast: float = 1.0, bound: float = 0.75):
        self.n_patterns = check_int(n_patterns, "n_patterns", 1, 1000)
        self.size = check_number(size, "size", 0.0, low_open=True)
        self.aspect_ratio = check_number(aspect_ratio, "aspect_ratio", 0.0, low_open=True)
        self.contrast = check_number(contrast, "contrast", 0.0)
        self.bound = check_number(bound, "bound", 0.0)
        self.dim = 3 * self.n_patterns  # (x, y, orientation) per pattern
        self.periods = None

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """(n, n_patterns, 3): centres x, y and orientation of each pattern of n images."""
        xy = rng.uniform(-self.bound, self.bound, size=(n, self.n_patterns, 2))
        ori = rng.uniform(0.0, np.pi, size=(n, self.n_patterns, 1))
        return np.concatenate([xy, ori], axis=2)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.tile([-self.bound, -self.bound, 0.0], self.n_patterns)
        hi = np.tile([self.bound, self.bound, np.pi], self.n_patterns)
        return lo, hi

    def render(self, params: np.ndarray, centres: np.ndarray) -> np.ndarray:
        """(n, R, R) float32 images on a square retina whose unit centres are ``centres`` (R,).

        Row index is y (increasing with the index), column index x.
        """
        params = np.asarray(params, np.float64).reshape(-1, self.n_patterns, 3)
        sy = self.size / 2
        sx = self.aspect_ratio * sy
        out = np.zeros((params.shape[0], centres.size, centres.size), np.float32)
        # u^2/2sx^2 + v^2/2sy^2 as the quadratic form a dx^2 + b dx dy + c dy^2 (u, v: dx, dy rotated
        # by the orientation), its coefficients in float64, the image in float32 (what GCAL reads):
        # one full-image exponential per pattern, the rest on rows and columns
        ix, iy = 0.5 / sx ** 2, 0.5 / sy ** 2
        f32 = np.float32
        for k in range(self.n_patterns):
            cx, cy, th = (params[:, k, i] for i in range(3))
            co, si = np.cos(th), np.sin(th)
            a = (co ** 2 * ix + si ** 2 * iy).astype(f32)[:, None, None]
            b = (2 * co * si * (ix - iy)).astype(f32)[:, None, None]
            c = (si ** 2 * ix + co ** 2 * iy).astype(f32)[:, None, None]
            dx = (centres[None, None, :] - cx[:, None, None]).astype(f32)   # (n, 1, R)
            dy = (centres[None, :, None] - cy[:, None, None]).astype(f32)   # (n, R, 1)
            np.maximum(out, np.exp(-((a * dx ** 2 + c * dy ** 2) + (b * dy) * dx)), out=out)
        return (np.float32(self.contrast) * out).astype(np.float32, copy=False)
