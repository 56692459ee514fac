"""Stimulus sources: where the maps' training vectors come from."""

from .base import ArraySource, StimulusSource, as_source
from .cortical import CorticalFeatures

__all__ = ["StimulusSource", "ArraySource", "as_source", "CorticalFeatures"]
