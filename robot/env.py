"""Gymnasium environments of the SoftArm: the arm alone, and reaching a target the cameras see.

:class:`SoftArmEnv` is the arm with no task (reward 0): pressures in, the gripper's camera
pixels and the driven joints' encoder angles out.  :class:`SoftArmReachEnv`, registered as
``cortexsim/SoftArmReach-v0`` when ``cortexsim.robot`` is imported, adds the task of the
visuo-motor controllers (Schulten & Zeller, section "Visuo-Motor Control in Robotics"): a
reachable target drawn like the evaluation's (:class:`cortexsim.robot.targets.TargetGenerator`),
shown as pixels, reward minus the pixel distance to it
(:func:`cortexsim.robot.controllers.plant.pixel_error`).

Both move the arm through an :class:`~cortexsim.robot.controllers.plant.ArmPlant` (one step:
send the command clipped to the action box, let the arm settle, look), the protocol of
training and ``cortexsim robot evaluate``, so a controller's ``act`` reproduces its ``reach``
(:mod:`cortexsim.robot.controllers.base`, :mod:`cortexsim.robot.policies`).

Seeding follows Gymnasium: ``reset(seed=s)`` seeds ``np_random`` (``None``: fresh entropy
the first time), and the arm's drift seed and the target are drawn from it, so one seed
gives one episode.  ``reset`` options: ``arm_seed`` (reset the arm with this drift seed, as
``ArmPlant(seed=...)`` does), ``keep_arm`` (leave the arm as the last episode left it, as the
evaluation does between targets: hysteresis and drift carry over) and, for the reach task,
``target`` (a ``(pixels (4,), position (3,))`` pair to reach instead of a drawn one).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from cortexsim.errors import ConfigError

from .arm import CommandError
from .controllers.plant import UNSEEN_PX, ArmPlant, pixel_error
from .registration import GRASP_ID, REACH_ID, register  # noqa: F401  (re-exported)
from .scene import DEFAULT_PRESET, load_preset

#: The observed encoder angles may pass the joint limits by this much (rad): MuJoCo's limits
#: are soft and the encoders quantise.
JOINT_MARGIN = 0.1
ARM_SEED_BOUND = 2**31


class SoftArmEnv(gymnasium.Env):
    """The SoftArm with no task: each step sends one pressure command, lets the arm settle, observes.

    Action (``Box``, bar): the pressure differences of the driven DoFs within
    ``pressure_box`` (default: the valves' whole span), then, for a variable-compliance
    preset, their mean pressures within the valves' range; an action outside the box is
    clipped to it, a NaN or a wrong shape raises :class:`~cortexsim.robot.arm.CommandError`.
    Observation (``Dict`` of ``Box``): ``gripper_px`` (u1, v1, u2, v2; :data:`UNSEEN_PX` where
    a camera does not see the gripper) and ``joint_angles`` (the driven encoders, rad).
    ``cameras=False`` skips rendering (the pixels are the marker centre's projection) for
    tests without OpenGL.  ``render_mode="rgb_array"``: both camera frames side by side.
    Truncated after ``max_steps`` steps; reward 0, never terminated.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, preset: str | Path | dict = DEFAULT_PRESET, settle_time: float = 5.0,
                 settle_tolerance: float = 1e-3, max_steps: int = 200, render: bool | None = None, *,
                 cameras: bool = True, render_mode: str | None = None, pressure_box: np.ndarray | None = None):
        if render is not None:
            warnings.warn("SoftArmEnv(render=...) is deprecated; use cameras=...", DeprecationWarning, stacklevel=2)
            cameras = render
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError("render_mode", f"must be None or 'rgb_array', got {render_mode!r}")
        if not (isinstance(max_steps, int) and max_steps >= 1):
            raise ConfigError("max_steps", f"must be an integer >= 1, got {max_steps!r}")
        arm_preset = preset if isinstance(preset, dict) else load_preset(preset)
        low, high = arm_preset["control"]["pressure_range"]
        n = len(arm_preset["control"]["driven"])
        span = high - low
        box = np.tile([-span, span], (n, 1)) if pressure_box is None else np.asarray(pressure_box, np.float64)
        self.plant = ArmPlant(arm_preset, box, settle_time=settle_time, settle_tolerance=settle_tolerance,
                              cameras=cameras)
        self.arm = self.plant.arm
        self.max_steps, self.render_mode = max_steps, render_mode
        # One frame per movement, each up to settle_time simulated seconds.
        self.metadata = {**self.metadata, "render_fps": 1.0 / settle_time}
        fixed = self.arm.fixed_compliance
        self.action_space = spaces.Box(np.concatenate([box[:, 0], [] if fixed else np.full(n, low)]),
                                       np.concatenate([box[:, 1], [] if fixed else np.full(n, high)]),
                                       dtype=np.float64)
        w, h = self.plant.image_size
        joints = self.arm.joint_ranges(self.arm.driven_joints)
        self.observation_space = spaces.Dict({
            "gripper_px": spaces.Box(UNSEEN_PX, np.array([w, h, w, h], np.float64), dtype=np.float64),
            "joint_angles": spaces.Box(joints[:, 0] - JOINT_MARGIN, joints[:, 1] + JOINT_MARGIN, dtype=np.float64),
        })
        self._steps = 0
        self._last = None  # the plant's Observation after the last reset or step

    # ------------------------------------------------------------- the API
    @property
    def action_low(self) -> np.ndarray:
        """Lower bounds of the action (the action space's ``low``)."""
        return self.action_space.low

    @property
    def action_high(self) -> np.ndarray:
        """Upper bounds of the action (the action space's ``high``)."""
        return self.action_space.high

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """Reset the arm (drift seed from ``np_random`` unless ``options`` say otherwise) and observe;
        returns (observation, info with the ground-truth gripper position)."""
        super().reset(seed=seed)
        opts = self._options(options)
        if not opts.get("keep_arm", False):
            arm_seed = opts.get("arm_seed")
            self.arm.reset(int(self.np_random.integers(ARM_SEED_BOUND)) if arm_seed is None else arm_seed)
        self._steps = 0
        self._begin(opts)
        self._last = self.plant.observe()
        return self._observation(), self._info()

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict[str, Any]]:
        """Send ``action``, settle, observe; returns (observation, reward, terminated, truncated, info:
        ground-truth gripper position, the pressure differences applied, the settling outcome)."""
        a = self.check_action(action)
        n = len(self.arm.driven_joints)
        sent, self._last = self.plant.move(a[:n], None if self.arm.fixed_compliance else a[n:])
        self._steps += 1
        settle = self.plant.last_settle
        info = {**self._info(), "command": sent.copy(), "settled": settle.settled, "settle_time": settle.time}
        reward, terminated = self._outcome()
        return self._observation(), reward, terminated, self._steps >= self.max_steps, info

    def check_action(self, action: Any) -> np.ndarray:
        """``action`` as a float array clipped to the action box; a :class:`CommandError` if it is not
        a finite vector of the action's length."""
        a = float_array(action)
        n = len(self.arm.driven_joints)
        what = (f"{n} pressure differences" if self.arm.fixed_compliance
                else f"{n} pressure differences then {n} mean pressures")
        allowed = (f"{what} (bar, DoFs {', '.join(self.arm.driven_joints)}) within "
                   f"[{', '.join(f'{x:g}' for x in self.action_low)}] .. "
                   f"[{', '.join(f'{x:g}' for x in self.action_high)}]")
        if a is None or a.shape != self.action_space.shape:
            shape = "not numeric" if a is None else f"shape {a.shape}"
            raise CommandError(f"action: need {allowed}; got {shape}: {action!r}")
        if not np.all(np.isfinite(a)):
            raise CommandError(f"action: must be finite, need {allowed}; got {a.tolist()}")
        return np.clip(a, self.action_low, self.action_high)

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: both cameras' frames side by side (H, 2W, 3), else None."""
        if self.render_mode != "rgb_array":
            return None
        return np.hstack(self.frames())

    def frames(self) -> list[np.ndarray]:
        """The two cameras' frames now (those of the last observation when the cameras observe)."""
        if self.plant.cameras and self.plant.last_images:
            return list(self.plant.last_images)
        return self.arm.cameras.render(self.arm.data)

    def get_state(self) -> dict[str, np.ndarray]:
        """The arm's whole physical state (:meth:`cortexsim.robot.arm.SoftArm.get_state`) and the step count."""
        return {**self.arm.get_state(), "env_steps": np.array(self._steps)}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`get_state` (bit-identically on the same preset and backend)."""
        state = dict(state)
        self._steps = int(state.pop("env_steps", 0))
        self.arm.set_state(state)
        self._last = self.plant.observe()

    def close(self) -> None:
        """Release the cameras' OpenGL context (:meth:`cortexsim.robot.arm.SoftArm.close`); may be repeated."""
        self.plant.close()

    # ---------------------------------------------------- task hooks
    OPTIONS: tuple[str, ...] = ("arm_seed", "keep_arm")

    def _options(self, options: dict[str, Any] | None) -> dict[str, Any]:
        opts = dict(options or {})
        unknown = sorted(set(opts) - set(self.OPTIONS))
        if unknown:
            raise ConfigError("options", f"unknown {unknown}; allowed: {', '.join(self.OPTIONS)}")
        check_arm_seed(opts.get("arm_seed"))
        return opts

    def _begin(self, opts: dict[str, Any]) -> None:
        """Set up the episode's task (after the arm's reset, before the first observation)."""

    def _observation(self) -> dict[str, np.ndarray]:
        px = np.where(np.isfinite(self._last.pixels), self._last.pixels, UNSEEN_PX)
        return {"gripper_px": px.astype(np.float64), "joint_angles": np.array(self._last.joints, np.float64)}

    def _info(self) -> dict[str, Any]:
        return {"gripper_position": self.arm.gripper_position()}

    def _outcome(self) -> tuple[float, bool]:
        return 0.0, False


class SoftArmReachEnv(SoftArmEnv):
    """Reach a target seen by the cameras (``cortexsim/SoftArmReach-v0``).

    ``preset``: a controller preset (``"trn"``, ``"kohonen"``, ``"dls"``, a
    ``scenes/robot_*.toml`` file or its settings dict) or a controller file (``.npz`` from
    ``cortexsim robot train``, whose preset is used): its arm, its command box (the action
    box), its settling protocol and its target box.  The observation adds ``target_px``
    (u1, v1, u2, v2).  Reward: minus the pixel error, or minus the image diagonal while a
    camera has lost the gripper.  Terminated when the error is at most ``success_px``;
    truncated after ``max_steps`` movements.  ``info`` adds ``target_position`` (m),
    ``error_px`` (inf while unseen), ``is_success``, and ``qpos`` (the model's joint
    positions: ground truth, the side channel of the model-based baseline's ``act``).
    """

    OPTIONS = (*SoftArmEnv.OPTIONS, "target")

    def __init__(self, preset: str | Path | dict = "trn", render_mode: str | None = None, max_steps: int = 20,
                 success_px: float = 1.0, cameras: bool = True):
        from .controllers.settings import command_box, pressure_box
        from .targets import TargetGenerator
        self.settings = reach_settings(preset)
        if not (isinstance(success_px, (int, float)) and success_px >= 0):
            raise ConfigError("success_px", f"must be a number >= 0, got {success_px!r}")
        self.success_px = float(success_px)
        w = self.settings["workspace"]
        super().__init__(self.settings["arm_preset"], w["settle_time"], w["settle_tolerance"], max_steps,
                         cameras=cameras, render_mode=render_mode, pressure_box=command_box(self.settings))
        self.targets = TargetGenerator(self.settings["arm_preset"], pressure_box(self.settings))
        width, height = self.plant.image_size
        self.lost_penalty = float(np.hypot(width, height))
        size = np.array([width, height] * 2, np.float64)
        self.observation_space = spaces.Dict({**self.observation_space.spaces,
                                              "target_px": spaces.Box(0.0, size, dtype=np.float64)})
        # A placeholder until the first reset draws the target.
        self.target_px, self.target_position = size / 2.0, self.arm.gripper_position()

    def _begin(self, opts: dict[str, Any]) -> None:
        if "target" not in opts:
            self.target_px, self.target_position = self.targets.draw(self.np_random)
            return
        target = opts["target"]
        pair = isinstance(target, (tuple, list)) and len(target) == 2
        px, pos = (float_array(target[0]), float_array(target[1])) if pair else (None, None)
        if (px is None or pos is None or px.shape != (4,) or pos.shape != (3,)
                or not (np.all(np.isfinite(px)) and np.all(np.isfinite(pos)))):
            raise ConfigError("options.target", "must be (pixels (u1, v1, u2, v2), position (x, y, z) in m), "
                                                f"finite, got {opts['target']!r}")
        if px not in self.observation_space["target_px"]:
            raise ConfigError("options.target", f"pixels must lie in both images, got {px.tolist()}")
        self.target_px, self.target_position = px, pos

    def _observation(self) -> dict[str, np.ndarray]:
        return {**super()._observation(), "target_px": self.target_px.copy()}

    def render(self) -> np.ndarray | None:
        """:meth:`SoftArmEnv.render` with the target marked (a green cross) in both frames."""
        if self.render_mode != "rgb_array":
            return None
        import cv2
        marked = []
        for k, frame in enumerate(self.frames()):
            frame = np.ascontiguousarray(frame).copy()
            # The centre of pixel j is j + 0.5 (cortexsim.robot.cameras): u falls in pixel floor(u).
            u, v = self.target_px[2 * k:2 * k + 2]
            cv2.drawMarker(frame, (int(u), int(v)), (0, 255, 0), cv2.MARKER_CROSS, 12, 1)
            marked.append(frame)
        return np.hstack(marked)

    def error_px(self) -> float:
        """The pixel error now (inf while a camera does not see the gripper)."""
        return pixel_error(self._last.pixels, self.target_px) if self._last.visible else float("inf")

    def _info(self) -> dict[str, Any]:
        err = self.error_px()
        return {**super()._info(), "target_position": self.target_position.copy(), "error_px": err,
                "is_success": bool(err <= self.success_px), "qpos": self.arm.data.qpos.copy()}

    def _outcome(self) -> tuple[float, bool]:
        err = self.error_px()
        return (-err if np.isfinite(err) else -self.lost_penalty), bool(err <= self.success_px)

    def get_state(self) -> dict[str, np.ndarray]:
        """:meth:`SoftArmEnv.get_state` plus the target."""
        return {**super().get_state(), "target_px": self.target_px.copy(),
                "target_position": self.target_position.copy()}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`get_state`."""
        state = dict(state)
        self.target_px = np.asarray(state.pop("target_px"), np.float64).copy()
        self.target_position = np.asarray(state.pop("target_position"), np.float64).copy()
        super().set_state(state)

    def close(self) -> None:
        """Release the cameras and the target generator's arm."""
        super().close()
        self.targets.close()


def reach_settings(preset: str | Path | dict) -> dict[str, Any]:
    """The validated controller preset behind ``preset`` (a kind, a preset file or dict, a controller file)."""
    from .controllers.settings import KINDS, load_settings, preset_path
    from .controllers.store import read_controller_file
    if isinstance(preset, dict):
        return preset if "arm_preset" in preset else load_settings(preset)
    if str(preset) in KINDS:
        return load_settings(preset_path(str(preset)))
    if Path(preset).suffix == ".npz":
        return read_controller_file(preset)[1]["settings"]
    return load_settings(preset)


def float_array(value: Any) -> np.ndarray | None:
    """``value`` as a new float64 array, or None if it is not numeric (a string, a dict, ragged lists)."""
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None


def check_arm_seed(seed: Any) -> int | None:
    """``options["arm_seed"]`` as an int (None: draw one), or a :class:`ConfigError` saying what is allowed."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not (isinstance(seed, (int, np.integer)) and 0 <= seed < 2**63):
        raise ConfigError("options.arm_seed", f"must be an integer in [0, 2**63), got {seed!r}")
    return int(seed)
