"""What every SoftArm controller returns from a movement, the shape of a controller, and how a
controller's reach loop becomes a Gymnasium policy.

A controller writes its reach loop once, as a generator (:data:`ReachSteps`) that yields each
pressure command and is sent back ``(sent command, observation)``; it returns the
:class:`Reach`.  :func:`run_reach` drives such a loop through an
:class:`~cortexsim.robot.controllers.plant.ArmPlant` (``reach()``), :class:`Policy` one move per
call of ``act(observation)`` through an environment (:mod:`cortexsim.robot.env`): the same
code, so the same commands on the same arm.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np

from .plant import UNSEEN_PX, ArmPlant, Observation, pixel_error
from .settings import command_box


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

    def act(self, observation: Mapping[str, np.ndarray], info: Mapping[str, Any] | None = None) -> np.ndarray:
        """The reach loop as a policy, one move per call (:class:`Policy`)."""

    def get_state(self) -> dict[str, np.ndarray]: ...

    def set_state(self, state: dict[str, np.ndarray]) -> None: ...


#: A reach loop: yields pressure commands, is sent ``(sent command, observation)`` after each
#: movement, returns the :class:`Reach`.
ReachSteps = Generator[np.ndarray, tuple[np.ndarray, Observation], Reach]


def run_reach(steps: ReachSteps, move: Callable[[np.ndarray], tuple[np.ndarray, Observation]]) -> Reach:
    """Drive a reach loop to its end, each command through ``move`` (e.g. ``ArmPlant.move``)."""
    try:
        command = next(steps)
        while True:
            command = steps.send(move(command))
    except StopIteration as stop:
        return stop.value


def split_observation(observation: Mapping[str, np.ndarray]) -> tuple[Observation, np.ndarray]:
    """(gripper observation with NaN where unseen, target pixels) of a reach environment's observation."""
    px = np.asarray(observation["gripper_px"], np.float64)
    px = np.where(px == UNSEEN_PX, np.nan, px)
    joints = np.asarray(observation["joint_angles"], np.float64)
    return Observation(px, joints), np.asarray(observation["target_px"], np.float64)


class Policy:
    """``act(observation) -> action``: the controller's own reach loop, one move per call.

    An episode of the reach environment (:class:`cortexsim.robot.env.SoftArmReachEnv`) made
    from the controller's preset then sends the same commands as ``reach()`` on the same
    arm.  A policy episode starts at the first ``act`` after :meth:`start_episode`, after
    the previous loop ended, or when the observation's target changes.  When the loop has
    ended (the controller would move no more), ``act`` sets :attr:`episode_done` and returns
    the command already applied (holding it); a caller reproducing ``reach()`` stops there
    instead of stepping, and calls :meth:`finish` when the environment ended the episode
    first (:func:`cortexsim.robot.policies.run_episode`).  :attr:`last_reach` is
    then the loop's :class:`Reach`.  ``policy_options`` go to the loop (e.g. the TRN's
    ``{"learn": True}``).  The applied command is the controller's command clipped to its
    preset's command box, as its plant would clip it.
    """

    settings: dict[str, Any]
    policy_options: Mapping[str, Any] = MappingProxyType({})
    episode_done: bool = False
    last_reach: Reach | None = None
    _episode: ReachSteps | None = None
    _episode_target: np.ndarray | None = None
    _applied: np.ndarray | None = None

    def policy_steps(self, target_px: np.ndarray, start: Observation, info: Mapping[str, Any]) -> ReachSteps:
        """The reach loop of one episode (``start``: the observation at its beginning)."""
        raise NotImplementedError

    def start_episode(self) -> None:
        """Forget the current episode: the next ``act`` begins a new reach."""
        self._episode, self.episode_done, self.last_reach = None, False, None

    def act(self, observation: Mapping[str, np.ndarray], info: Mapping[str, Any] | None = None) -> np.ndarray:
        """The next action (pressure differences, then mean pressures for a variable-compliance arm)."""
        obs, target = split_observation(observation)
        try:
            if self._episode is None or self.episode_done or not np.array_equal(target, self._episode_target):
                self.start_episode()
                self._episode, self._episode_target = self.policy_steps(target, obs, info or {}), target
                command = next(self._episode)
            else:
                command = self._episode.send((self._applied, obs))
        except StopIteration as stop:
            self._episode, self.episode_done, self.last_reach = None, True, stop.value
            box = command_box(self.settings)
            return self._action(box.mean(axis=1) if self._applied is None else self._applied)
        box = command_box(self.settings)
        self._applied = np.clip(np.asarray(command, np.float64), box[:, 0], box[:, 1])
        return self._action(self._applied)

    def finish(self, observation: Mapping[str, np.ndarray], info: Mapping[str, Any] | None = None) -> None:
        """Show the loop the last observation of an episode the environment ended (success or
        time limit): a loop that ends there runs its tail (the TRN's continued learning); the
        action it would take next is dropped."""
        if self._episode is not None and not self.episode_done:
            self.act(observation, info)

    def _action(self, differences: np.ndarray) -> np.ndarray:
        control = self.settings["arm_preset"]["control"]
        if control["fixed_compliance"]:
            return differences.copy()
        # ArmPlant's mean pressures: the middle of the valves' range.
        return np.concatenate([differences, np.full(len(differences), np.mean(control["pressure_range"]))])
