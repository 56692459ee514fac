"""Time series for prediction benchmarks (numpy only, foundation layer).

``mackey_glass`` (the delay equation of Mackey & Glass 1977, the benchmark of
Martinetz, Berkovich & Schulten 1993), ``lorenz`` and ``henon`` (chaotic flows
and maps for tests), and ``delay_embed`` (delay-coordinate inputs and a
future target).
"""

from .chaotic_maps import henon, lorenz
from .embedding import delay_embed
from .mackey_glass import mackey_glass

__all__ = ["mackey_glass", "delay_embed", "lorenz", "henon"]
