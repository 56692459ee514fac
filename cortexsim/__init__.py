"""cortexsim: topology-representing maps in brains and robots.

After Schulten & Zeller, *Topology Representing Maps and Brain Function*.
Heavy modules (Taichi) load on first use, so ``import cortexsim`` is cheap.
"""

from __future__ import annotations

import os as _os

# Taichi prints a banner to stdout when imported; cortexsim reports the arch it
# got itself, and stdout must stay clean for `--json` output.
_os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "false")

__version__ = "0.2.0"  # the one place the version is defined (pyproject.toml reads it)

_LAZY = {
    "SOM": ("cortexsim.models.som", "SOM"),
    "ElasticNet": ("cortexsim.models.elastic_net", "ElasticNet"),
    "NeuralGas": ("cortexsim.models.neural_gas", "NeuralGas"),
    "TopologyRepresentingNetwork": ("cortexsim.models.trn", "TopologyRepresentingNetwork"),
    "GrowingNeuralGas": ("cortexsim.models.gng", "GrowingNeuralGas"),
    "LocalLinearMap": ("cortexsim.models.local_linear", "LocalLinearMap"),
    "NeuralGasRegressor": ("cortexsim.models.ng_regressor", "NeuralGasRegressor"),
    "GCAL": ("cortexsim.models.gcal", "GCAL"),
    "CorticalFeatures": ("cortexsim.features.cortical", "CorticalFeatures"),
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        mod, attr = _LAZY[name]
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module 'cortexsim' has no attribute {name!r}")


__all__ = ["__version__", *_LAZY]
