"""Parameter sweeps on Ray: grids of runs, their order parameters, one table.

``run_sweep(cfg, axes, seeds, out_dir)`` / ``resume_sweep(dir)`` and the
``cortexsim sweep`` command (:mod:`cortexsim.sweeps.cli`).  Ray is imported
only when a sweep actually runs.
"""

from .engine import SweepResult, resume_sweep, run_sweep
from .grid import ParamAxis, SweepPoint, grid_points, parse_param

__all__ = ["run_sweep", "resume_sweep", "SweepResult", "ParamAxis", "SweepPoint", "grid_points", "parse_param"]
