"""The three paths of a two-thread kernel (:mod:`cortexsim.kernels.two_core`), forced in turn."""

from __future__ import annotations

from collections.abc import Iterator

# both threads working; one thread alone from the start (no partner); a hand-over in the middle of
# a launch (every wait counted as slow at once)
PATHS = {"both": {}, "alone": {"wait_spins": 0}, "hand-over": {"slow_spins": 1, "max_slow": 1}}


def thread_paths(two) -> Iterator[str]:
    """Yield each path's name with ``two``'s wait limits set for it; the defaults are back after."""
    from cortexsim.kernels.two_core import MAX_SLOW, SLOW_SPINS, WAIT_SPINS

    try:
        for name, limits in PATHS.items():
            two.wait_spins, two.slow_spins, two.max_slow = WAIT_SPINS, SLOW_SPINS, MAX_SLOW
            for key, value in limits.items():
                setattr(two, key, value)
            yield name
    finally:
        two.wait_spins, two.slow_spins, two.max_slow = WAIT_SPINS, SLOW_SPINS, MAX_SLOW
