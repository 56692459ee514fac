"""Fitted models survive a re-initialisation of Taichi on another arch.

Re-initialising frees every Taichi ndarray.  A model fitted before the switch
keeps its state (parked in numpy just before, rebuilt on the new arch at its
next use): its weights, predictions and graph are the ones it had, and it
trains on.  Before this, reading such a model's weights read freed memory
(garbage, or a crash).
"""

import numpy as np
import pytest

import conftest


@pytest.fixture
def other_arch() -> str:
    others = [a for a in conftest.TEST_ARCHS if a != "cpu"]
    if not others:
        pytest.skip("needs a second Taichi arch (vulkan: mesa-vulkan-drivers)")
    return others[0]


def test_models_fitted_before_a_switch_keep_their_state(other_arch):
    import cortexsim
    from cortexsim import backend

    x = np.random.default_rng(0).random((600, 3)).astype(np.float32)
    som = cortexsim.SOM(shape=(6, 7), sigma=(2.0, 0.5), n_steps=600, random_state=1, arch="cpu").fit(x)
    trn = cortexsim.TopologyRepresentingNetwork(n_units=20, n_steps=600, random_state=2, arch="cpu").fit(x)
    w, labels, edges = som.weights_, som.predict(x[:50]), trn.edges_
    centres = trn.predict(x[:50])
    backend.init(other_arch)
    np.testing.assert_array_equal(som.weights_, w)
    np.testing.assert_array_equal(som.predict(x[:50]), labels)
    np.testing.assert_array_equal(trn.edges_, edges)
    np.testing.assert_array_equal(trn.predict(x[:50]), centres)
    backend.init("cpu")  # and back: the state moves again
    np.testing.assert_array_equal(som.weights_, w)
    som.partial_fit(x[:20])  # trains on, on the arch now in use
    assert not np.array_equal(som.weights_, w)


def test_gcal_fitted_before_a_switch_keeps_its_state(other_arch):
    import cortexsim
    from cortexsim import backend

    m = cortexsim.GCAL(v1_density=10.0, lgn_density=12.0, retina_density=12.0, n_iterations=6, random_state=3,
                       arch="cpu").fit()
    before = m.get_state()
    backend.init(other_arch)
    after = m.get_state()
    for name in ("w_aff", "w_exc", "w_inh", "theta", "avg"):
        np.testing.assert_array_equal(after[name], before[name], err_msg=name)
    m.partial_fit(n_iterations=2)  # trains on, on the arch now in use
    assert m.t_ == 8 and not np.array_equal(m.weights_, before["w_aff"])
    backend.init("cpu")
