"""Orientation preference and selectivity from sine gratings (cortexsim.analysis.gratings)."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.analysis.gratings import feature_responder, image_responder, measure_orientation, sine_grating
from cortexsim.errors import ConfigError


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| between orientations, the short way round (period pi)."""
    d = np.abs(a - b) % np.pi
    return np.minimum(d, np.pi - d)


def test_grating_bars_run_along_the_orientation():
    c = np.linspace(-1, 1, 41)
    g = sine_grating(c, orientation=0.0, phase=0.0, frequency=2.0)
    assert np.allclose(g, g[:, :1])                 # theta = 0: constant along x (rows are y)
    g = sine_grating(c, orientation=np.pi / 2, phase=0.0, frequency=2.0)
    assert np.allclose(g, g[:1, :])
    assert g.min() >= 0 and g.max() <= 1


def test_vector_average_recovers_oriented_filters():
    """Units that are rectified Gabor filters of known orientation: the measured preference is theirs."""
    c = np.linspace(-0.5, 0.5, 33)
    y, x = np.meshgrid(c, c, indexing="ij")
    true = np.linspace(0, np.pi, 12, endpoint=False) + 0.1
    f = 2.4
    filters = np.stack([np.exp(-(x ** 2 + y ** 2) / (2 * 0.15 ** 2))
                        * np.cos(2 * np.pi * f * (-x * np.sin(t) + y * np.cos(t))) for t in true])

    def respond_images(images):
        return np.maximum(np.einsum("nij,kij->nk", images - 0.5, filters), 0)

    m = measure_orientation(image_responder(respond_images, c, frequency=f), 8, 4)
    assert np.degrees(_angle_diff(m.preference, true)).max() < 3
    assert np.all(m.selectivity > 0.3) and np.all(m.selectivity <= 1)
    # an unoriented (isotropic) unit is not selective
    iso = np.exp(-(x ** 2 + y ** 2) / (2 * 0.05 ** 2))
    m_iso = measure_orientation(image_responder(lambda im: np.einsum("nij,ij->n", im, iso)[:, None], c), 8, 4)
    assert m_iso.selectivity[0] < 0.05


def test_gratings_on_a_trained_som_agree_with_its_weights(cpu):
    """The SOM's sheet measured with gratings gives the preference its weights encode (arg(w3 + i w4) / 2)."""
    from cortexsim.features import CorticalFeatures
    from cortexsim.models import SOM

    src = CorticalFeatures(extent=(20.0, 20.0), periodic=True, q=4.0, z=0.0)
    som = SOM(shape=(20, 20), sigma=(6.0, 1.2), epsilon=(0.3, 0.05), n_steps=20_000, init="random",
              random_state=2).fit(src)
    w = som.weights_.reshape(20, 20, 5)
    from_weights = (np.angle(w[..., 2] + 1j * w[..., 3]) % (2 * np.pi)) / 2
    strength = np.hypot(w[..., 2], w[..., 3])
    assert np.median(strength) > 1.0  # the map is orientation-selective, so there is something to compare
    m = measure_orientation(feature_responder(w, (20.0, 20.0), q=4.0, width=2.0, frequency=0.1), 8, 4)
    diff = np.degrees(_angle_diff(m.preference, from_weights))
    sel = strength > np.median(strength)
    # measured here: median 0.2 deg, largest 1.5 deg over the more selective half
    assert np.median(diff[sel]) < 1 and diff[sel].max() < 5
    # the selectivity measured follows the weights' orientation strength
    assert np.corrcoef(m.selectivity.ravel(), strength.ravel())[0, 1] > 0.8


def test_bad_protocol_raises_config_error():
    with pytest.raises(ConfigError, match="n_orientations"):
        measure_orientation(lambda t, p: np.zeros(3), n_orientations=4)
    with pytest.raises(ConfigError, match="n_phases"):
        measure_orientation(lambda t, p: np.zeros(3), n_phases=2)
    with pytest.raises(ConfigError, match="weights"):
        feature_responder(np.zeros((4, 4, 3)), (4, 4), q=1, width=1, frequency=0.1)


def test_stability_index_known_values():
    from cortexsim.analysis.gratings import stability_index

    rng = np.random.default_rng(0)
    a = rng.uniform(0, np.pi, (64, 64))
    assert stability_index(a, a) == pytest.approx(1.0)
    assert stability_index((a + np.pi / 2) % np.pi, a) == pytest.approx(-1.0)
    assert stability_index(a + np.pi, a) == pytest.approx(1.0)      # orientations: period pi
    assert abs(stability_index(rng.uniform(0, np.pi, a.shape), a)) < 0.03
    assert stability_index((a + np.pi / 8) % np.pi, a) == pytest.approx(0.5)
    with pytest.raises(ConfigError):
        stability_index(a[:3], a)


def test_phase_sampling_sets_the_measurement_noise():
    """Units at different positions (as a sheet's are): the grating's phase at a unit's centre
    then depends on the orientation, so with 4 phases its peak over phase falls short of the
    true peak by up to 1 - cos(45 deg), differently per orientation, which moves the measured
    preference of a weakly tuned unit by degrees; 16 phases (the GCAL presets' protocol) find
    it to a fraction of a degree whatever the phases' offset (measured: 4 phases 3.9-5.1 deg
    worst, 16 phases 0.2 deg)."""
    c = np.linspace(-1, 1, 49)
    y, x = np.meshgrid(c, c, indexing="ij")
    rng = np.random.default_rng(3)
    true = rng.uniform(0, np.pi, 60)
    cx, cy = rng.uniform(-0.5, 0.5, (2, 60))
    f = 2.4
    filters = np.stack([np.exp(-((x - a) ** 2 + (y - b) ** 2) / (2 * 0.1 ** 2))
                        * np.cos(2 * np.pi * f * (-(x - a) * np.sin(t) + (y - b) * np.cos(t)))
                        for t, a, b in zip(true, cx, cy)])
    grating = image_responder(lambda im: np.maximum(np.einsum("nij,kij->nk", im - 0.5, filters), 0), c, frequency=f)

    def worst_error_deg(n_phases: int, offset: float) -> float:
        m = measure_orientation(lambda th, ph: grating(th, ph + offset), 8, n_phases)
        return float(np.degrees(_angle_diff(m.preference, true)).max())

    fine = max(worst_error_deg(16, off) for off in (0.0, np.pi / 16))
    coarse = min(worst_error_deg(4, off) for off in (0.0, np.pi / 4))
    assert fine < 0.5
    assert coarse > 2.0


def test_stability_index_matches_the_unit_interval_form():
    """Stevens et al.'s SI with preferences scaled to [0, 1) (difference folded into [0, 0.5]):
    SI = 2 (1 - 2 mean(d) - 0.5), the same number as the radian form."""
    from cortexsim.analysis.gratings import stability_index

    rng = np.random.default_rng(5)
    a = rng.uniform(0, np.pi, (30, 30))
    b = (a + rng.normal(0, 0.4, a.shape)) % np.pi
    d = np.abs(a - b) / np.pi
    d = np.where(d >= 0.5, 1 - d, d)
    assert stability_index(a, b) == pytest.approx(2 * ((1 - 2 * d.mean()) - 0.5), abs=1e-12)
