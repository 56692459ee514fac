"""The models as scikit-learn estimators (fit, partial_fit, predict, transform, score)."""

from .elastic_net import ElasticNet
from .gcal import GCAL
from .gng import GrowingNeuralGas
from .local_linear import LocalLinearMap
from .neural_gas import NeuralGas
from .ng_regressor import NeuralGasRegressor
from .som import SOM
from .trn import TopologyRepresentingNetwork

__all__ = ["SOM", "ElasticNet", "NeuralGas", "TopologyRepresentingNetwork", "GrowingNeuralGas",
           "LocalLinearMap", "NeuralGasRegressor", "GCAL"]
