"""The learned grasp as a Gymnasium environment: ``cortexsim/SoftArmGrasp-v0``.

The world and the trial are :mod:`cortexsim.robot.grasp_task`'s (Sarkar & Schulten 1995): a
bar lies on the table, the arm looks from :data:`~cortexsim.robot.grasp_task.LOOK_POSE`, and
a grasp succeeds when the bar rises by :data:`~cortexsim.robot.grasp_task.SUCCESS_LIFT` held
between the fingers.  ``reset`` does :func:`~cortexsim.robot.grasp_task.run_grasp`'s set-up
(arm reset with a drift seed, servo to the look pose, bar placed, half a second to rest); the
bar's pose is drawn by :func:`~cortexsim.robot.grasp_task.sample_object_pose` from ``np_random``.

Action (``Box`` of 6): the five joint set-points (rad) for the integrating joint servo
(:class:`cortexsim.robot.servo.JointServo`), then the gripper (``>= 0`` open, ``< 0``
closed).  One step: a changed gripper command opens the fingers, or closes them and waits
(settle up to 2 s, then 1 s); a changed set-point is servoed to along the joint-space path
(``move_along``, from the last set-point or at first from the encoders), followed by 1 s
with the fingers closed; a step that changes nothing waits 1 s.  These are the stages of
:meth:`cortexsim.robot.controllers.grasp.GraspController.grasp`, so :class:`GraspPolicy`
(pre-grasp open, grasp open, grasp closed, pre-grasp closed) reproduces ``run_grasp``.
Observation: what the controller is given -- the bar's centroid in both cameras
(``object_px``, :data:`~cortexsim.robot.controllers.plant.UNSEEN_PX` where unseen), its
principal axis per camera (``object_axis``, rad modulo pi, 0 where unseen), the five
encoders and the two finger encoders.  Reward 1 on the step the grasp succeeds (terminated),
else 0; truncated after ``max_steps`` steps.  ``info``: the bar's ground-truth pose and lift.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from cortexsim.errors import ConfigError

from .arm import CommandError, SoftArm
from .controllers.plant import UNSEEN_PX
from .env import ARM_SEED_BOUND, JOINT_MARGIN, check_arm_seed, float_array
from .grasp_task import (LOOK_POSE, ObjectPose, ObjectView, grasp_succeeded, object_pose, place_object,
                         sample_object_pose, see_object)
from .scene import DOF_NAMES, SCENES_DIR
from .servo import JointServo

GRASP_PRESET = SCENES_DIR / "softarm_grasp.toml"
FINGER_MARGIN = 0.005   # m: the finger encoders may pass their soft limits by this much
HOLD_TIME = 1.0         # s waited after closing, after a move with the fingers closed, and on a hold


class SoftArmGraspEnv(gymnasium.Env):
    """Grasp and lift the bar on the table (``cortexsim/SoftArmGrasp-v0``); see the module docstring.

    ``reset`` options: ``arm_seed`` (the drift seed instead of one drawn from ``np_random``)
    and ``object_pose`` (``(x, y, yaw)`` in m and rad instead of a drawn pose).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, preset: str | Path | dict = GRASP_PRESET, render_mode: str | None = None,
                 max_steps: int = 8):
        if render_mode not in (None, "rgb_array"):
            raise ConfigError("render_mode", f"must be None or 'rgb_array', got {render_mode!r}")
        if not (isinstance(max_steps, int) and max_steps >= 1):
            raise ConfigError("max_steps", f"must be an integer >= 1, got {max_steps!r}")
        self.arm = SoftArm(preset)
        self.servo = JointServo(self.arm)   # refuses an arm without all five DoFs driven
        self.render_mode, self.max_steps = render_mode, max_steps
        c = self.arm.preset["cameras"]
        size = np.array([c["width"], c["height"]] * 2, np.float64)
        joints = self.arm.joint_ranges()
        fingers = self.arm.model.jnt_range[[self.arm.model.joint(n).id for n in ("finger_left", "finger_right")]]
        self.action_space = spaces.Box(np.r_[np.full(len(DOF_NAMES), -math.pi), -1.0],
                                       np.r_[np.full(len(DOF_NAMES), math.pi), 1.0], dtype=np.float64)
        self.observation_space = spaces.Dict({
            "object_px": spaces.Box(UNSEEN_PX, size, dtype=np.float64),
            "object_axis": spaces.Box(-math.pi / 2, math.pi / 2, (2,), dtype=np.float64),
            "joint_angles": spaces.Box(joints[:, 0] - JOINT_MARGIN, joints[:, 1] + JOINT_MARGIN, dtype=np.float64),
            "fingers": spaces.Box(fingers[:, 0] - FINGER_MARGIN, fingers[:, 1] + FINGER_MARGIN, dtype=np.float64),
        })
        self._steps, self._setpoint, self._closed, self._rest_z = 0, None, None, 0.0
        self._view: ObjectView | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """``run_grasp``'s set-up with a drawn (or given) drift seed and bar pose; returns (observation, info)."""
        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = sorted(set(opts) - {"arm_seed", "object_pose"})
        if unknown:
            raise ConfigError("options", f"unknown {unknown}; allowed: arm_seed, object_pose")
        arm_seed = check_arm_seed(opts.get("arm_seed"))
        pose = opts.get("object_pose")
        if pose is not None:
            given = float_array(pose)
            if given is None or given.shape != (3,) or not np.all(np.isfinite(given)):
                raise ConfigError("options.object_pose", f"must be (x, y, yaw), finite (m, rad), got {pose!r}")
            pose = ObjectPose(*map(float, given))
        self.arm.reset(int(self.np_random.integers(ARM_SEED_BOUND)) if arm_seed is None else arm_seed)
        self.servo = JointServo(self.arm)
        self.servo.move(LOOK_POSE)
        place_object(self.arm, sample_object_pose(self.np_random) if pose is None else pose)
        self.arm.step(0.5)
        self._rest_z = object_pose(self.arm)[1]
        self._steps, self._setpoint, self._closed = 0, None, None
        return self._observe(), self._info()

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict[str, Any]]:
        """One grasp stage (see the module docstring); reward 1 when the bar is lifted and held."""
        a = float_array(action)
        if a is None or a.shape != self.action_space.shape or not np.all(np.isfinite(a)):
            raise CommandError(f"action: need 6 finite numbers, the set-points of {', '.join(DOF_NAMES)} (rad, "
                               f"within +-pi) then the gripper (>= 0 open, < 0 closed), got {action!r}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        q, closed = a[:len(DOF_NAMES)], bool(a[-1] < 0)
        arm, changed = self.arm, False
        if closed != self._closed:
            changed, self._closed = True, closed
            if closed:
                arm.close_gripper()
                arm.settle(2.0, 1e-3)
                arm.step(HOLD_TIME)
            else:
                arm.open_gripper()
        if self._setpoint is None or not np.array_equal(q, self._setpoint):
            changed = True
            self.servo.move_along(arm.encoder_angles() if self._setpoint is None else self._setpoint, q)
            self._setpoint = q.copy()
            if closed:
                arm.step(HOLD_TIME)
        if not changed:
            arm.step(HOLD_TIME)
        self._steps += 1
        obs, info = self._observe(), self._info()
        return obs, float(info["is_success"]), info["is_success"], self._steps >= self.max_steps, info

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: both cameras' frames side by side (H, 2W, 3), else None."""
        return np.hstack(self.arm.cameras.render(self.arm.data)) if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        """Release the cameras' OpenGL context; may be repeated."""
        self.arm.close()

    def _observe(self) -> dict[str, np.ndarray]:
        self._view = see_object(self.arm)
        px, axis = self._view.pixels, self._view.angles
        return {"object_px": np.where(np.isfinite(px), px, UNSEEN_PX),
                "object_axis": np.where(np.isfinite(axis), axis, 0.0),
                "joint_angles": self.arm.encoder_angles(), "fingers": self.arm.finger_positions()}

    def _info(self) -> dict[str, Any]:
        pose, z = object_pose(self.arm)
        lift = float(z - self._rest_z)
        return {"object_pose": np.array([pose.x, pose.y, pose.yaw]), "lift_m": lift,
                "is_success": grasp_succeeded(lift, self.arm.finger_positions())}


class GraspPolicy:
    """A grasp controller (``plan(view)``, e.g. :class:`~cortexsim.robot.controllers.grasp.GraspController`)
    as a policy: plan from the first observation, then pre-grasp (open), grasp (open), close,
    lift back to the pre-grasp pose (closed); then :attr:`episode_done` (the action returned
    then holds the last one).  An unseen bar ends the episode at once."""

    def __init__(self, controller: Any):
        self.controller = controller
        self.start_episode()

    def start_episode(self) -> None:
        """The next ``act`` plans anew."""
        self._plan: list[np.ndarray] | None = None
        self.episode_done = False
        self._last = np.r_[LOOK_POSE, 1.0]

    def act(self, observation: dict[str, np.ndarray], info: dict[str, Any] | None = None) -> np.ndarray:
        """The next stage's action (set-points, gripper)."""
        if self._plan is None:
            px = np.asarray(observation["object_px"], np.float64)
            seen = px != UNSEEN_PX
            if not seen.all():
                self._plan = []
            else:
                view = ObjectView(px, np.asarray(observation["object_axis"], np.float64), True)
                q_pre, q_grasp = self.controller.plan(view)
                self._plan = [np.r_[q_pre, 1.0], np.r_[q_grasp, 1.0], np.r_[q_grasp, -1.0], np.r_[q_pre, -1.0]]
        if not self._plan:
            self.episode_done = True
            return self._last.copy()
        self._last = self._plan.pop(0)
        return self._last.copy()
