"""Reachable targets for the SoftArm controllers, shown to them as camera pixels.

A target is a point the gripper can reach: the settled gripper position of a
random pressure command from the workspace box, on a *nominal* copy of the arm
(no drift, no hysteresis, no creep, so that the target does not depend on the
arm's history).  The controller is given only its projection into the two
cameras ``(u1, v1, u2, v2)`` (:func:`cortexsim.robot.cameras.project_points`), as the real
system saw a target object through its cameras; the 3-D position is kept for
evaluation in millimetres.  Targets too close to an image border are redrawn.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np

from cortexsim.errors import ConfigError

from .arm import SoftArm
from .cameras import project_points

# Pixels kept clear of the image border: the vision rejects a blob that touches it.
BORDER_MARGIN_PX = 12.0
_MAX_DRAWS_PER_TARGET = 50


@dataclass(frozen=True)
class Targets:
    """``pixels`` (n, 4) as the cameras see them, ``positions`` (n, 3) ground truth in metres."""

    pixels: np.ndarray
    positions: np.ndarray

    def __len__(self) -> int:
        return len(self.pixels)

    def workspace_size_mm(self) -> float:
        """Mean side of the targets' bounding box (mm): the "dimensions of the workspace"."""
        return float(np.mean(np.ptp(self.positions, axis=0)) * 1000.0)


def nominal_preset(preset: dict[str, Any]) -> dict[str, Any]:
    """The same arm without drift, hysteresis and creep (a history-free reference)."""
    p = copy.deepcopy(preset)
    p["drift"]["enabled"] = False
    p["hysteresis"]["enabled"] = False
    p["pressure_dynamics"]["creep"] = False
    return p


class TargetGenerator:
    """Draws reachable targets in the workspace ``pressure_box`` (bar, per driven DoF)."""

    def __init__(self, preset: dict[str, Any], pressure_box: np.ndarray):
        self.arm = SoftArm(nominal_preset(preset))
        self.box = np.asarray(pressure_box, np.float64)
        if self.box.shape != (len(self.arm.driven_joints), 2) or np.any(self.box[:, 0] >= self.box[:, 1]):
            raise ConfigError("workspace.pressure_box", f"needs one [low, high] per driven DoF "
                                                        f"({len(self.arm.driven_joints)}), got {self.box.tolist()}")
        c = self.arm.preset["cameras"]
        self.width, self.height = c["width"], c["height"]
        self.cam_ids = [self.arm.model.camera(name).id for name in c["names"]]

    def project(self, point: np.ndarray) -> np.ndarray:
        """``(u1, v1, u2, v2)`` of a world point."""
        m, d = self.arm.model, self.arm.data
        return np.concatenate([project_points(m, d, i, point, self.width, self.height) for i in self.cam_ids])

    def _inside(self, px: np.ndarray) -> bool:
        u, v = px[0::2], px[1::2]
        return bool(np.all(np.isfinite(px)) and np.all(u > BORDER_MARGIN_PX) and np.all(v > BORDER_MARGIN_PX)
                    and np.all(u < self.width - BORDER_MARGIN_PX) and np.all(v < self.height - BORDER_MARGIN_PX))

    def draw(self, rng: np.random.Generator, gains: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One target: (pixels (4,), position (3,)).

        ``gains``: the muscles' drift multipliers to draw with (default: fresh muscles, all 1).
        A drifted arm's reachable volume moves -- a held joint's pair drifting apart tilts
        the whole arm -- so a target reachable by the fresh arm may be out of reach of the
        drifted one; with its gains the target is one the arm can reach now.
        """
        if gains is not None:
            gains = np.asarray(gains, np.float64)
            if gains.shape != self.arm.drift.gains.shape or not np.all(np.isfinite(gains)) or np.any(gains <= 0):
                raise ConfigError("gains", f"must be {self.arm.drift.gains.shape[0]} finite positive "
                                           f"muscle gains, got {gains.tolist()}")
        for _ in range(_MAX_DRAWS_PER_TARGET):
            diff = rng.uniform(self.box[:, 0], self.box[:, 1])
            self.arm.reset(0)          # fresh muscles (gains 1) and the neutral pose
            if gains is not None:
                self.arm.drift.gains = gains.copy()
            self.arm.command(None if self.arm.fixed_compliance else
                             np.full(len(diff), np.mean(self.arm.pressure_range)), diff)
            self.arm.settle(max_time=3.0, tolerance=1e-4)
            pos = self.arm.gripper_position()
            px = self.project(pos)
            if self._inside(px):
                return px, pos
        raise ConfigError("workspace.pressure_box", "no target in this box is visible to both cameras")

    def sample(self, n: int, seed: int) -> Targets:
        """A seeded set of n targets across the workspace."""
        rng = np.random.default_rng([int(seed), 7])
        px, pos = zip(*(self.draw(rng) for _ in range(n)))
        return Targets(np.array(px), np.array(pos))

    def close(self) -> None:
        self.arm.close()
