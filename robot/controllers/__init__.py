"""Visuo-motor controllers of the SoftArm (Schulten & Zeller, section "Visuo-Motor Control in Robotics").

``trn``: topology representing network with per-unit Jacobians (eqs. [2]-[3]);
``kohonen``: the Kohonen sensory-motor map (eqs. [4]-[10]); ``dls``: the
model-based baseline.  :func:`build_controller` makes one from a controller
preset (:mod:`cortexsim.robot.controllers.settings`); :mod:`cortexsim.robot.controllers.store`
saves and reloads them, :mod:`cortexsim.robot.controllers.training` and
:mod:`cortexsim.robot.controllers.evaluation` train and measure them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import Controller, Reach
from .plant import ArmPlant, Observation, pixel_error
from .settings import command_box, load_settings, pressure_box

# Targets drawn to size the TRN's initial prototype box (they are not training trials).
_INIT_TARGETS = 20


def build_controller(settings: dict[str, Any], seed: int, plant: ArmPlant, generator=None) -> Controller:
    """A fresh (untrained) controller of the preset's kind for this plant."""
    kind = settings["controller"]["kind"]
    if kind == "trn":
        from .trn import TRNController
        if generator is None:
            raise ValueError("the TRN controller needs a target generator to size its prototypes")
        px = generator.sample(_INIT_TARGETS, seed=seed + 1_000_003).pixels
        return TRNController(settings, plant.n_outputs, np.stack([px.min(0), px.max(0)]),
                             pressure_box(settings), seed)
    if kind == "kohonen":
        from .kohonen import KohonenController
        return KohonenController(settings, plant.n_outputs, plant.joint_range, plant.image_size,
                                 pressure_box(settings), seed)
    from .dls import DLSController
    return DLSController(settings)


def make_plant(settings: dict[str, Any], seed: int) -> ArmPlant:
    """The arm as the controllers see it, with the preset's command box and settling protocol."""
    w = settings["workspace"]
    return ArmPlant(settings["arm_preset"], command_box(settings), seed=seed,
                    settle_time=w["settle_time"], settle_tolerance=w["settle_tolerance"])


def make_targets(settings: dict[str, Any]):
    from ..targets import TargetGenerator
    return TargetGenerator(settings["arm_preset"], pressure_box(settings))


__all__ = ["ArmPlant", "Controller", "Observation", "Reach", "build_controller", "load_settings",
           "make_plant", "make_targets", "pixel_error"]
