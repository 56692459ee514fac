"""What a learned controller may touch: pressures out, camera pixels and encoders in.

:class:`ArmPlant` wraps :class:`cortexsim.robot.arm.SoftArm` with one fixed movement
protocol (send the command, let the arm settle, look through the cameras) so
that every controller, during training and evaluation, sees the arm the same
way the real system did.  The ground-truth gripper position is exposed
separately (:meth:`ArmPlant.true_position`) for evaluation only.  The Gymnasium
environments (:mod:`cortexsim.robot.env`) move the arm through an :class:`ArmPlant`, so a
policy sees exactly what a controller's reach loop sees.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..arm import SettleResult, SoftArm

#: What the Gymnasium observations hold for a camera that does not see the gripper (a Box
#: space cannot hold NaN); :class:`Observation` keeps NaN.
UNSEEN_PX = -1.0


@dataclass(frozen=True)
class Observation:
    """After a movement: gripper pixels (u1, v1, u2, v2; NaN if unseen) and encoder angles."""

    pixels: np.ndarray
    joints: np.ndarray

    @property
    def visible(self) -> bool:
        return bool(np.all(np.isfinite(self.pixels)))


def pixel_error(a: np.ndarray, b: np.ndarray) -> float:
    """Mean over the two cameras of the image-plane distance (px) between two (u1, v1, u2, v2)."""
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    return float(0.5 * (np.hypot(d[0], d[1]) + np.hypot(d[2], d[3])))


class ArmPlant:
    """A SoftArm driven by pressure differences within ``pressure_box`` (bar, per driven DoF).

    Commands are clipped to the box (the valves' usable range for this task).
    ``settle_time`` / ``settle_tolerance``: each movement waits until the
    gripper is still (``SoftArm.settle``) or that many simulated seconds pass;
    the slow creep may still be relaxing, as on the real arm.
    ``cameras=False``: no rendering; the gripper's pixels are the analytic projection of
    the marker centre (NaN outside an image), for fast tests without OpenGL.
    """

    def __init__(self, preset: dict[str, Any], pressure_box: np.ndarray, seed: int = 0,
                 settle_time: float = 2.5, settle_tolerance: float = 2e-3, cameras: bool = True):
        self.arm = SoftArm(preset)
        self.arm.reset(seed)
        self.box = np.asarray(pressure_box, np.float64)
        self.settle_time, self.settle_tolerance = settle_time, settle_tolerance
        self.cameras = cameras
        self.n_moves = 0
        self.last_settle: SettleResult | None = None   # the outcome of the last movement's settling
        self.last_images: list[np.ndarray] = []        # the frames of the last observe() (cameras only)
        self._mean = None if self.arm.fixed_compliance else np.full(len(self.box), np.mean(self.arm.pressure_range))

    @property
    def n_outputs(self) -> int:
        return len(self.box)

    @property
    def joint_range(self) -> np.ndarray:
        """(n, 2) encoder range of the driven joints (what normalises proprioception, eq. [5])."""
        m = self.arm.model
        return np.array([m.jnt_range[m.joint(name).id] for name in self.arm.driven_joints], np.float64)

    @property
    def image_size(self) -> tuple[int, int]:
        c = self.arm.preset["cameras"]
        return c["width"], c["height"]

    def clip(self, pressures: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(pressures, np.float64), self.box[:, 0], self.box[:, 1])

    def move(self, pressures: np.ndarray, mean: np.ndarray | None = None) -> tuple[np.ndarray, Observation]:
        """Send (clipped) pressure differences, settle, observe; returns (sent pressures, observation).

        ``mean``: the mean pressures of a variable-compliance arm (default: the middle of the
        valves' range); ignored with fixed compliance.
        """
        sent = self.clip(pressures)
        self.arm.command(self._mean if mean is None or self._mean is None else mean, sent)
        self.last_settle = self.arm.settle(self.settle_time, self.settle_tolerance)
        self.n_moves += 1
        return sent, self.observe()

    def observe(self) -> Observation:
        """The gripper's pixels (u1, v1, u2, v2; NaN where unseen) and the driven encoders."""
        if not self.cameras:
            return Observation(self.projected_pixels(), self.arm.driven_encoder_angles())
        obs = self.arm.observe()
        self.last_images = obs["images"]
        return Observation(obs["gripper_px"], obs["joint_angles"])

    def projected_pixels(self) -> np.ndarray:
        """The analytic projection of the marker centre into both cameras, NaN outside an image."""
        from ..cameras import project_points
        c = self.arm.preset["cameras"]
        m, d = self.arm.model, self.arm.data
        px = np.concatenate([project_points(m, d, m.camera(name).id, self.arm.gripper_position(),
                                            c["width"], c["height"]) for name in c["names"]])
        size = np.array([c["width"], c["height"]] * 2, np.float64)
        inside = (px >= 0) & (px <= size)
        seen = inside[0::2] & inside[1::2]
        return np.where(np.repeat(seen, 2), px, np.nan)

    def true_position(self) -> np.ndarray:
        """Ground truth (m): evaluation only, never given to a learned controller."""
        return self.arm.gripper_position()

    def close(self) -> None:
        self.arm.close()
