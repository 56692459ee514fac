"""Gymnasium-shaped wrapper: pressures in, camera pixels and encoder angles out.

``gymnasium`` is not a dependency; :class:`SoftArmEnv` follows its API
(``reset(seed=...) -> (obs, info)``, ``step(action) -> (obs, reward,
terminated, truncated, info)``) with plain ``low``/``high`` arrays in place of
``gymnasium.spaces.Box``.  The reward is 0: tasks (reaching a target seen by
the cameras) are defined by the controllers of a later issue.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .arm import SoftArm
from .scene import DEFAULT_PRESET


class SoftArmEnv:
    """Each step sends one pressure command, lets the arm settle and observes.

    Action: the pressure differences of the driven DoFs, followed (for a
    variable-compliance preset) by their mean pressures, in bar.
    Observation: ``{"gripper_px": (4,), "joint_angles": (n,)}``; ``gripper_px``
    is NaN where a camera does not see the gripper.  With ``render=False`` the
    cameras are skipped and ``gripper_px`` is the analytic projection of the
    marker centre (for fast tests without OpenGL).
    """

    def __init__(self, preset: str | Path | dict = DEFAULT_PRESET, settle_time: float = 5.0,
                 settle_tolerance: float = 1e-3, max_steps: int = 200, render: bool = True):
        self.arm = SoftArm(preset)
        self.settle_time, self.settle_tolerance = settle_time, settle_tolerance
        self.max_steps, self.render = max_steps, render
        n = len(self.arm.driven_joints)
        low, high = self.arm.pressure_range
        span = high - low
        lo = [-span] * n + ([] if self.arm.fixed_compliance else [low] * n)
        hi = [span] * n + ([] if self.arm.fixed_compliance else [high] * n)
        self.action_low, self.action_high = np.array(lo), np.array(hi)
        self._steps = 0

    def _observe(self) -> dict[str, np.ndarray]:
        if self.render:
            obs = self.arm.observe()
            return {"gripper_px": obs["gripper_px"], "joint_angles": obs["joint_angles"]}
        from .cameras import project_points
        c = self.arm.preset["cameras"]
        m, d = self.arm.model, self.arm.data
        ids = [m.camera(name).id for name in c["names"]]
        px = np.concatenate([project_points(m, d, i, self.arm.gripper_position(), c["width"], c["height"])
                             for i in ids])
        return {"gripper_px": px, "joint_angles": self.arm.joint_angles()}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.arm.reset(0 if seed is None else seed)
        self._steps = 0
        return self._observe(), {"gripper_position": self.arm.gripper_position()}

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=float)
        n = len(self.arm.driven_joints)
        diff = action[:n]
        mean = None if self.arm.fixed_compliance else action[n:]
        if action.shape != self.action_low.shape:
            from .arm import CommandError
            raise CommandError(f"action: need {self.action_low.shape[0]} values, got shape {action.shape}")
        self.arm.command(mean, diff)
        result = self.arm.settle(self.settle_time, self.settle_tolerance)
        self._steps += 1
        info = {"gripper_position": self.arm.gripper_position(), "settled": result.settled,
                "settle_time": result.time}
        return self._observe(), 0.0, False, self._steps >= self.max_steps, info

    def get_state(self) -> dict[str, np.ndarray]:
        """The arm's whole physical state (:meth:`robot.arm.SoftArm.get_state`) and the step count."""
        return {**self.arm.get_state(), "env_steps": np.array(self._steps)}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`get_state` (bit-identically on the same preset and backend)."""
        state = dict(state)
        self._steps = int(state.pop("env_steps", 0))
        self.arm.set_state(state)

    def close(self) -> None:
        self.arm.close()
