"""Models with a scikit-learn-like face (fit, partial_fit, transform/predict)."""

from .elastic_net import ElasticNet
from .som import SOM

__all__ = ["SOM", "ElasticNet"]
