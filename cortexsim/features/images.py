"""Local features of images: position, orientation and anisotropy from the structure tensor.

The seed ("Development of Maps in the Visual Cortex") characterises the local
features of training images by ellipses with an eccentricity epsilon and an
angle phi, and the set by their mean-square spread sigma in (epsilon, phi)
space; a pointillist painting (Seurat) has no anisotropy, sigma ~ 0.

For a grey image I smoothed at scale ``sigma_d`` the structure tensor
(Bigun & Granlund 1987; scikit-image ``feature.structure_tensor``)

    S = G_w * [[I_r I_r, I_r I_c], [I_r I_c, I_c I_c]]       (window G_w of width ``window``)

has eigenvalues l1 >= l2 >= 0.  The local anisotropy (coherence) is
a = (l1 - l2) / (l1 + l2) in [0, 1] and the orientation of the local
structure (the line, normal to the gradient) is
phi = (atan2(2 S_rc, S_cc - S_rr) / 2 + pi/2) mod pi, measured from the
x (column) axis towards the row axis.  A stimulus is the
5-D cortical vector

    v = (x, y, g a cos 2phi, g a sin 2phi, 0)

with (x, y) the pixel position scaled to ``extent`` and ``g`` (``gain``, in the
units of x and y) the weight given to the anisotropy.  The set's spread is
sigma = sqrt(<a^2>) (rms of the anisotropy vector a e^{2 i phi}), so each of the
two orientation components has variance g^2 sigma^2 / 2, and the map is
where the fixed-q model with q_eff = g sigma is: its orientation columns
appear when q_eff > q* = sqrt(e) sigma_h (docs/phase_transition.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ConfigError

# grey-level images that scikit-image ships (skimage.data); colour ones are converted
NATURAL_IMAGES = ("camera", "astronaut", "coffee", "chelsea", "grass", "gravel", "brick", "rocket")


def load_image(name: str) -> np.ndarray:
    """A scikit-image sample image as a float grey image in [0, 1]."""
    from skimage import color, data, img_as_float

    if not hasattr(data, name):
        raise ConfigError("features.images", f"{name!r} is not a scikit-image sample image; "
                          f"allowed e.g.: {', '.join(NATURAL_IMAGES)}")
    img = img_as_float(getattr(data, name)())
    if img.ndim == 3:
        img = color.rgb2gray(img[..., :3])
    return img


def pointillist_image(shape: tuple[int, int] = (256, 256), n_dots: int = 3000, radius: float = 2.5,
                      seed: int = 0) -> np.ndarray:
    """An isotropic test image: round dots of random grey levels on a grey canvas
    (Seurat's pointillism, reduced to its geometry: no local direction)."""
    rng = np.random.default_rng(seed)
    h, w = shape
    img = np.full(shape, 0.5)
    rr, cc = np.mgrid[0:h, 0:w]
    for y, x, g in zip(rng.uniform(0, h, n_dots), rng.uniform(0, w, n_dots), rng.uniform(0, 1, n_dots)):
        y0, y1, x0, x1 = int(max(0, y - radius - 1)), int(min(h, y + radius + 2)), int(max(0, x - radius - 1)), int(min(w, x + radius + 2))
        d2 = (rr[y0:y1, x0:x1] - y) ** 2 + (cc[y0:y1, x0:x1] - x) ** 2
        img[y0:y1, x0:x1][d2 <= radius ** 2] = g
    return img


@dataclass(frozen=True)
class LocalFeatures:
    """Per sampled pixel: position (row, col) in [0, 1), orientation phi in [0, pi), anisotropy a in [0, 1]."""

    pos: np.ndarray
    phi: np.ndarray
    anisotropy: np.ndarray

    @property
    def sigma(self) -> float:
        """sqrt(<a^2>): rms spread of the anisotropy vector a e^{2 i phi} (Schulten & Zeller's sigma)."""
        return float(np.sqrt(np.mean(self.anisotropy ** 2)))


def local_features(img: np.ndarray, sigma_d: float = 1.0, window: float = 4.0, stride: int = 2,
                   min_energy: float = 1e-4) -> LocalFeatures:
    """Structure-tensor features on a grid of every ``stride``-th pixel (away from the border).

    Pixels with almost no gradient energy (l1 + l2 < ``min_energy`` times the image's
    mean energy: flat sky, saturated areas) have no defined structure and are
    left out, as a retina sees no feature there.
    """
    from skimage.feature import structure_tensor
    from skimage.filters import gaussian

    im = gaussian(np.asarray(img, np.float64), sigma_d)
    s_rr, s_rc, s_cc = structure_tensor(im, sigma=window, order="rc")
    tr = s_rr + s_cc
    disc = np.sqrt((s_rr - s_cc) ** 2 + 4 * s_rc ** 2)
    b = int(np.ceil(2 * window))
    sl = (slice(b, im.shape[0] - b, stride), slice(b, im.shape[1] - b, stride))
    tr, disc, s_rr, s_rc, s_cc = tr[sl], disc[sl], s_rr[sl], s_rc[sl], s_cc[sl]
    keep = tr > min_energy * tr.mean()
    a = np.where(keep, disc / np.where(tr > 0, tr, 1.0), 0.0)
    phi = (0.5 * np.arctan2(2 * s_rc, s_cc - s_rr) + np.pi / 2) % np.pi
    rows, cols = np.mgrid[sl]
    pos = np.stack([rows / im.shape[0], cols / im.shape[1]], axis=-1)
    return LocalFeatures(pos[keep], phi[keep], np.clip(a[keep], 0, 1))


class ImageFeatures:
    """A :class:`~cortexsim.features.base.StimulusSource` of local image features.

    Parameters
    ----------
    images : scikit-image sample names (see ``NATURAL_IMAGES``) and/or 2-D arrays.
    extent : (Lx, Ly) that the image area maps to (lattice units in the presets).
    gain : g, the scale of the anisotropy components (same units as x, y).
    periodic : x, y wrap around (as on a torus sheet; the images are treated as tiles).
    sigma_d, window, stride : of :func:`local_features`.
    """

    def __init__(self, images: Sequence[str | np.ndarray] = ("camera",), extent: tuple[float, float] = (32.0, 32.0),
                 gain: float = 8.0, periodic: bool = True, sigma_d: float = 1.0, window: float = 4.0,
                 stride: int = 2):
        if not images:
            raise ConfigError("features.images", "give at least one image")
        if not (gain >= 0 and np.isfinite(gain)):
            raise ConfigError("features.gain", f"must be a number >= 0, got {gain!r}")
        feats = [local_features(load_image(im) if isinstance(im, str) else np.asarray(im, np.float64),
                                sigma_d, window, stride) for im in images]
        self.features = LocalFeatures(np.concatenate([f.pos for f in feats]),
                                      np.concatenate([f.phi for f in feats]),
                                      np.concatenate([f.anisotropy for f in feats]))
        lx, ly = float(extent[0]), float(extent[1])
        self.extent, self.gain = (lx, ly), float(gain)
        f = self.features
        self.pool = np.stack([f.pos[:, 1] * lx, f.pos[:, 0] * ly,
                              gain * f.anisotropy * np.cos(2 * f.phi), gain * f.anisotropy * np.sin(2 * f.phi),
                              np.zeros(len(f.phi))], axis=1).astype(np.float32)
        self.dim = 5
        self.periods = (lx, ly, None, None, None) if periodic else None

    @property
    def sigma(self) -> float:
        """The set's anisotropy spread sigma = sqrt(<a^2>) (dimensionless)."""
        return self.features.sigma

    @property
    def q_effective(self) -> float:
        """g sigma: the fixed-q model with the same orientation-component variance."""
        return self.gain * self.sigma

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.pool[rng.integers(0, len(self.pool), size=n)]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.array([0.0, 0.0, -self.gain, -self.gain, 0.0], np.float32)
        hi = np.array([self.extent[0], self.extent[1], self.gain, self.gain, 0.0], np.float32)
        return lo, hi
