"""scikit-learn's own estimator checks (``parametrize_with_checks``) on every cortexsim estimator.

The instances are small (a few units, a few hundred online steps) so that the
whole set runs in under a minute on the cpu; the same checks on the other test
archs (``CORTEXSIM_TEST_ARCHS``, e.g. vulkan) are marked slow, and there run on the
SOM, the elastic net and the neural gas only: the three kernel families with a
parallel GPU mode (the TRN adds the CHL graph to the neural gas's kernels; the
local maps' kernels are serial ones), which keeps CI within its 30 minutes.  The checks that
cannot pass are listed below with the reason; they run as strict xfails, so one
that starts to pass is reported.  (scikit-learn itself skips the array-API and pandas checks when
those are not installed; it says so in the test report.)
"""

from __future__ import annotations

import pytest
from conftest import TEST_ARCHS
from sklearn.utils.estimator_checks import parametrize_with_checks

from cortexsim.models import (SOM, ElasticNet, GrowingNeuralGas, LocalLinearMap, NeuralGas, NeuralGasRegressor,
                              TopologyRepresentingNetwork)


def estimators(arch: str) -> list:
    """Small instances on ``arch`` (GrowingNeuralGas runs in numpy: cpu only)."""
    out = [
        SOM(shape=(1, 3), sigma=(1.0, 0.3), epsilon=(0.5, 0.05), n_steps=300, random_state=0, arch=arch),
        ElasticNet(shape=(1, 3), k_width=(1.0, 0.1), n_steps=300, random_state=0, arch=arch),
        NeuralGas(3, lam=(2.0, 0.01), n_steps=300, random_state=0, arch=arch),
        TopologyRepresentingNetwork(3, lam=(2.0, 0.01), n_steps=300, random_state=0, arch=arch),
        LocalLinearMap(5, n_steps=300, random_state=0, arch=arch),
        # 5 units as LocalLinearMap: the same compiled local-map kernels serve both
        NeuralGasRegressor(5, n_steps=300, random_state=0, arch=arch),
    ]
    return out + [GrowingNeuralGas(max_units=3, insert_every=20, n_steps=300, random_state=0)] * (arch == "cpu")


#: Checks every estimator fails, and why.
FAILS_ALL = {
    "check_n_features_in_after_fitting":
        "data of the wrong width is refused with cortexsim's one error style, a ConfigError (a ValueError) "
        "naming the argument: 'X: must have 4 columns (features), got 1'; the check matches scikit-learn's "
        "own sentence 'X has 1 features, but ... is expecting 4 features as input'",
    "check_dtype_object":
        "non-numeric entries (here a dict) are refused with a ConfigError (a ValueError naming X), as every "
        "bad input is (tests/test_validation.py); the check wants numpy's TypeError to pass through",
}

#: Checks only some estimators fail, and why.
FAILS_SOME = {
    LocalLinearMap: {
        "check_fit2d_predict1d":
            "predict(x) with one 1-D sample still answers (M,) for one release, with a DeprecationWarning, "
            "as the 0.1 API did (the README lists the rename); it becomes the ValueError the check wants "
            "in the next release",
    },
}


def expected_failed_checks(estimator) -> dict[str, str]:
    return {**FAILS_ALL, **FAILS_SOME.get(type(estimator), {})}


@parametrize_with_checks(estimators("cpu"), expected_failed_checks=expected_failed_checks, xfail_strict=True)
def test_scikit_learn_estimator_checks(estimator, check):
    check(estimator)


@pytest.mark.slow
@parametrize_with_checks([e for a in TEST_ARCHS if a != "cpu" for e in estimators(a)[:3]],
                         expected_failed_checks=expected_failed_checks, xfail_strict=True)
def test_scikit_learn_estimator_checks_on_the_gpu_path(estimator, check):
    """The same on the other test archs (vulkan through lavapipe, here): ``-m slow``."""
    check(estimator)
