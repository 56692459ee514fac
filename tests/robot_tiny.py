"""A tiny TRN controller preset for the robot training tests (a few units, a few steps)."""

from __future__ import annotations

from pathlib import Path

TEMPLATE = """
[arm]
preset = "{scenes}/softarm_3dof.toml"
[workspace]
pressure_low = [-1.0, -1.0, -1.0]
pressure_high = [1.0, 1.0, 1.0]
settle_time = {settle_time}
[controller]
kind = "trn"
n_units = {n_units}
n_steps = {n_steps}
lam = [3.0, 0.5]
epsilon = [0.3, 0.05]
coop_range = [4.0, 0.5]
theta_epsilon = [0.7, 0.3]
jacobian_epsilon = [0.7, 0.3]
explore = [0.3, 0.1]
n_corrections = 1
"""


def write_tiny_preset(path: Path, n_units: int, n_steps: int, settle_time: float) -> Path:
    """Write the preset to ``path`` (its arm preset from the shipped scenes) and return the path."""
    from cortexsim.robot.scene import SCENES_DIR

    path.write_text(TEMPLATE.format(scenes=SCENES_DIR, n_units=n_units, n_steps=n_steps,
                                    settle_time=settle_time))
    return path
