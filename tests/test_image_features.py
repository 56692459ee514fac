"""Structure-tensor features: known orientations, isotropy, the stimulus-source protocol."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.features.base import StimulusSource
from cortexsim.features.images import ImageFeatures, local_features, pointillist_image


def stripes(angle: float, size: int = 96, period: float = 8.0) -> np.ndarray:
    """Lines at ``angle`` from the x (column) axis: intensity varies along the normal."""
    r, c = np.mgrid[0:size, 0:size].astype(float)
    normal = -c * np.sin(angle) + r * np.cos(angle)
    return np.sin(2 * np.pi * normal / period)


@pytest.mark.parametrize("angle", [0.0, np.pi / 6, np.pi / 2, 2.5])
def test_stripes_give_their_orientation_and_full_anisotropy(angle):
    f = local_features(stripes(angle))
    # circular mean of 2 phi (orientation is defined mod pi)
    mean_phi = (np.angle(np.mean(np.exp(2j * f.phi))) / 2) % np.pi
    diff = abs((mean_phi - angle + np.pi / 2) % np.pi - np.pi / 2)
    assert diff < 0.05
    assert np.median(f.anisotropy) > 0.9 and f.sigma > 0.9


def test_pointillist_image_is_far_less_anisotropic_than_natural_ones():
    dots = local_features(pointillist_image(seed=1))
    natural = ImageFeatures(("camera", "brick"), extent=(32.0, 32.0), gain=8.0)
    assert dots.sigma < 0.6 * natural.sigma
    # an isotropic image has no preferred orientation either
    assert abs(np.mean(np.exp(2j * dots.phi))) < 0.1


def test_image_source_follows_the_protocol_and_scales_features():
    src = ImageFeatures(("camera",), extent=(20.0, 10.0), gain=5.0)
    assert isinstance(src, StimulusSource) and src.dim == 5
    x = src.sample(5000, np.random.default_rng(0))
    assert x.shape == (5000, 5) and x.dtype == np.float32
    lo, hi = src.bounds()
    assert (x >= lo - 1e-6).all() and (x <= hi + 1e-6).all()
    assert x[:, 0].max() > 15 and x[:, 1].max() > 7.5  # positions span the extent
    amp = np.hypot(x[:, 2], x[:, 3])
    assert amp.max() <= 5.0 + 1e-5
    assert np.sqrt(np.mean(amp ** 2)) == pytest.approx(src.q_effective, rel=0.05)
    assert src.periods == (20.0, 10.0, None, None, None)
