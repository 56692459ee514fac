"""The GCAL estimator: scikit-learn face, seeding, resuming, persistence, parameter checks."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import clone

from cortexsim.analysis.gratings import image_responder, measure_orientation
from cortexsim.errors import ConfigError
from cortexsim.models.gcal import GCAL

SMALL = dict(v1_density=10.0, lgn_density=12.0, retina_density=12.0, n_iterations=12)


def test_chunked_and_resumed_training_equals_one_run(cpu, tmp_path):
    whole = GCAL(random_state=4, **SMALL).fit()
    parts = GCAL(random_state=4, **SMALL).initialize()
    parts.train_steps(None, 5)
    saved = tmp_path / "gcal.npz"
    parts.save(saved)
    resumed = GCAL.load(saved)
    resumed.train_steps(None, 7)
    assert resumed.t_ == whole.t_ == 12
    np.testing.assert_array_equal(resumed.weights_, whole.weights_)
    np.testing.assert_array_equal(resumed.threshold_, whole.threshold_)
    other = GCAL(random_state=5, **SMALL).fit()
    assert not np.array_equal(other.weights_, whole.weights_)


def test_pickle_and_clone(cpu):
    m = GCAL(random_state=1, **SMALL).fit()
    m2 = pickle.loads(pickle.dumps(m))
    m.partial_fit(n_iterations=3)
    m2.partial_fit(n_iterations=3)
    np.testing.assert_array_equal(m.weights_, m2.weights_)
    c = clone(m)
    assert c.get_params() == m.get_params() and not hasattr(c, "t_")


def test_fit_on_given_images_and_respond(cpu):
    m = GCAL(random_state=0, **SMALL).initialize()
    R = m.geometry_.n_retina
    imgs = m.source_.render(m.source_.sample(4, np.random.default_rng(0)), m.retina_centres_)
    m.partial_fit(imgs)
    assert m.t_ == 4
    r = m.respond(imgs[:2])
    assert r.shape == (2, m.geometry_.n_v1, m.geometry_.n_v1) and r.max() > 0
    with pytest.raises(ConfigError, match="X"):
        m.partial_fit(np.zeros((2, R + 1, R)))
    meas = measure_orientation(image_responder(m.respond, m.retina_centres_), 8, 4)
    assert meas.preference.shape == (m.geometry_.n_v1,) * 2
    assert np.all((meas.preference >= 0) & (meas.preference < np.pi))


def test_l_model_defaults_and_fixed_threshold(cpu):
    # the paper's L model: the same gamma_O, gamma_A and threshold as GCAL, held fixed
    m = GCAL(gain_control=False, homeostasis=False, random_state=0, **SMALL).fit()
    assert m.params_.lgn_strength == 14.0 and m.params_.aff_strength == 1.5
    np.testing.assert_array_equal(m.threshold_, np.float32(0.2))
    g = GCAL(**SMALL).initialize()
    assert g.params_.lgn_strength == 14.0 and g.params_.aff_strength == 1.5


@pytest.mark.parametrize("field,value", [("v1_density", 0.5), ("area", -1.0), ("n_iterations", 0),
                                         ("gain_control", "yes"), ("smoothing", 1.0), ("contrast", -5),
                                         ("n_patterns", 0), ("lgn_strength", float("nan"))])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        GCAL(**{**SMALL, field: value}).initialize()


def test_fit_on_a_stimulus_source(cpu):
    from cortexsim.features.gcal_stimuli import ElongatedGaussians

    low = ElongatedGaussians(contrast=0.1)
    a = GCAL(random_state=0, **SMALL).fit(low)
    b = GCAL(random_state=0, **SMALL).fit()          # the default source: 100 % contrast
    assert a.t_ == b.t_ == 12 and not np.array_equal(a.weights_, b.weights_)
    # 10 % contrast drives V1 less than 100 %: the smoothed activity stays lower
    assert a.average_activity_.mean() < b.average_activity_.mean()


def test_training_images_are_the_rotated_gaussians():
    # ElongatedGaussians.render evaluates a quadratic form in float32; against the formula in its
    # docstring, in float64 with explicitly rotated coordinates
    from cortexsim.features.gcal_stimuli import ElongatedGaussians

    src = ElongatedGaussians(contrast=0.7)
    params = src.sample(6, np.random.default_rng(3))
    centres = np.linspace(-1.2, 1.2, 37)
    got = src.render(params, centres)
    sy = src.size / 2
    sx = src.aspect_ratio * sy
    y, x = np.meshgrid(centres, centres, indexing="ij")
    want = np.zeros(got.shape)
    for i, pats in enumerate(params):
        for cx, cy, th in pats:
            u = (x - cx) * np.cos(th) + (y - cy) * np.sin(th)
            v = -(x - cx) * np.sin(th) + (y - cy) * np.cos(th)
            want[i] = np.maximum(want[i], np.exp(-u ** 2 / (2 * sx ** 2) - v ** 2 / (2 * sy ** 2)))
    want *= 0.7
    assert got.dtype == np.float32 and want.max() > 0.5
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)


def test_crossing_patterns_are_combined_by_their_maximum():
    # the paper's model (imagen's Composite) takes the brighter pattern where two overlap: two
    # crossed Gaussians at one centre give the contrast there, not twice it
    from cortexsim.features.gcal_stimuli import ElongatedGaussians

    src = ElongatedGaussians(contrast=0.5)
    centres = np.linspace(-0.5, 0.5, 41)                         # centres[20] == 0
    img = src.render(np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, np.pi / 2]]]), centres)[0]
    one = src.render(np.array([[[0.0, 0.0, 0.0], [5.0, 5.0, 0.0]]]), centres)[0]   # the second far away
    assert img[20, 20] == pytest.approx(0.5, rel=1e-6) and img.max() <= np.float32(0.5)
    # along the first pattern's long axis (y = 0) the second adds nothing once it has faded
    np.testing.assert_allclose(img[20, 30:], one[20, 30:], atol=1e-7)
