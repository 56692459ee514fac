"""Models with a scikit-learn-like face (fit, partial_fit, transform/predict)."""

from .elastic_net import ElasticNet
from .gng import GrowingNeuralGas
from .neural_gas import NeuralGas
from .som import SOM
from .trn import TopologyRepresentingNetwork

__all__ = ["SOM", "ElasticNet", "NeuralGas", "TopologyRepresentingNetwork", "GrowingNeuralGas"]
