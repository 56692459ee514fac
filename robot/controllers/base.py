"""What every SoftArm controller returns from a movement, and the shape of a controller."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .plant import ArmPlant, Observation, pixel_error


@dataclass
class Reach:
    """One goal-directed movement: the commands sent and what the cameras saw after each.

    ``errors_px[i]`` is the pixel error after movement i (0 = the coarse move);
    NaN where the cameras lost the gripper.
    """

    commands: list[np.ndarray] = field(default_factory=list)
    observations: list[Observation] = field(default_factory=list)
    errors_px: list[float] = field(default_factory=list)

    def record(self, command: np.ndarray, obs: Observation, target_px: np.ndarray) -> float:
        err = pixel_error(obs.pixels, target_px) if obs.visible else float("nan")
        self.commands.append(command)
        self.observations.append(obs)
        self.errors_px.append(err)
        return err

    @property
    def n_corrections(self) -> int:
        """Movements after the first (the corrective steps)."""
        return max(len(self.commands) - 1, 0)

    @property
    def final_error_px(self) -> float:
        return self.errors_px[-1] if self.errors_px else float("nan")


class Controller(Protocol):
    kind: str
    settings: dict[str, Any]

    def reach(self, plant: ArmPlant, target_px: np.ndarray, target_position: np.ndarray | None = None) -> Reach:
        """Move the gripper to the target seen at ``target_px``.  Learned controllers ignore
        ``target_position`` (ground truth); the model-based baseline needs it."""

    def train_trial(self, plant: ArmPlant, target_px: np.ndarray, rng: np.random.Generator) -> Reach:
        """One learning step (a trial movement and the update it teaches)."""

    def get_state(self) -> dict[str, np.ndarray]: ...

    def set_state(self, state: dict[str, np.ndarray]) -> None: ...
