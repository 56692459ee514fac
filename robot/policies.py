"""Policies in the reach environment, measured as ``cortexsim robot evaluate`` measures controllers.

A policy is anything with ``act(observation, info=None) -> action``: the trained
controllers (:class:`cortexsim.robot.controllers.base.Policy`: their own reach loop, one
move per step), or :class:`RandomPolicy`, the chance baseline.  :func:`run_episode` steps one
episode; :func:`evaluate_policy` reaches a set of targets in turn with the evaluation's
protocol (the arm reset once with the drift seed, then carried from target to target), and
returns the statistics of :func:`cortexsim.robot.controllers.evaluation.summarize`.  For the
TRN, with the environment made from the controller's preset and ``success_px`` at most its
``tolerance_px``, the errors equal those of ``cortexsim robot evaluate`` with the same
``--targets`` and ``--seed`` (tests/test_robot_gym.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium
import numpy as np

from .controllers.evaluation import summarize
from .targets import Targets


class Acting(Protocol):
    def act(self, observation: dict[str, np.ndarray], info: dict[str, Any] | None = None) -> np.ndarray:
        """The next action for ``observation`` (``info``: the environment's last info)."""


class RandomPolicy:
    """Uniformly random actions within ``action_space``'s bounds, from its own seeded stream."""

    episode_done = False

    def __init__(self, action_space: gymnasium.spaces.Box, seed: int | None = None):
        self.low, self.high = action_space.low.copy(), action_space.high.copy()
        self.rng = np.random.default_rng(seed)

    def act(self, observation: dict[str, np.ndarray], info: dict[str, Any] | None = None) -> np.ndarray:
        """A uniform draw from the action box (the observation is ignored)."""
        return self.rng.uniform(self.low, self.high)


@dataclass
class Episode:
    """One episode: movements made, the summed reward, how it ended and the last info."""

    moves: int
    total_reward: float
    terminated: bool
    truncated: bool
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def final_error_px(self) -> float:
        """The pixel error at the end (NaN if a camera had lost the gripper)."""
        err = float(self.info["error_px"])
        return err if np.isfinite(err) else float("nan")


def run_episode(env: gymnasium.Env, policy: Acting, observation: dict[str, np.ndarray],
                info: dict[str, Any]) -> Episode:
    """Step ``env`` with ``policy`` from a reset's (observation, info) until the environment
    ends the episode or the policy's reach loop has ended (its ``episode_done``); a policy
    with ``finish`` is shown the last observation when the environment ended it."""
    if hasattr(policy, "start_episode"):
        policy.start_episode()
    moves, total, terminated, truncated = 0, 0.0, False, False
    while not (terminated or truncated):
        action = policy.act(observation, info)
        if getattr(policy, "episode_done", False):
            break  # the controller would move no more: holding its command would be one more movement
        observation, reward, terminated, truncated, info = env.step(action)
        moves, total = moves + 1, total + float(reward)
    if (terminated or truncated) and hasattr(policy, "finish"):
        policy.finish(observation, info)   # e.g. the TRN's continued learning from the last movement
    return Episode(moves, total, terminated, truncated, info)


def evaluate_policy(env: gymnasium.Env, policy: Acting, targets: Targets, seed: int) -> dict[str, Any]:
    """Reach every target in turn, as :func:`~cortexsim.robot.controllers.evaluation.evaluate_controller`.

    The first episode resets the arm with drift seed ``seed`` (``options["arm_seed"]``, as
    ``ArmPlant(seed=seed)``); later ones keep it (``options["keep_arm"]``), so hysteresis and
    drift act as on the real system.  ``targets``: e.g. ``env.unwrapped.targets.sample(n, seed)``,
    the evaluation's targets.  Corrections count the movements after the first (a TRN move
    lost by a camera and redone counts here, not in its ``Reach``).  Adds ``success_rate``
    (episodes the environment terminated) and ``mean_moves``.
    """
    px, mm, moves, successes = [], [], [], 0
    for k, target in enumerate(zip(targets.pixels, targets.positions)):
        options = {"target": target, **({"arm_seed": int(seed)} if k == 0 else {"keep_arm": True})}
        observation, info = env.reset(seed=int(seed) if k == 0 else None, options=options)
        episode = run_episode(env, policy, observation, info)
        px.append(episode.final_error_px)
        mm.append(float(np.linalg.norm(episode.info["gripper_position"] - target[1]) * 1000.0))
        moves.append(episode.moves)
        successes += bool(episode.terminated)
    result = summarize(np.array(px), np.array(mm), np.maximum(np.array(moves) - 1, 0), targets.workspace_size_mm())
    return {**result, "success_rate": successes / max(len(targets), 1), "mean_moves": float(np.mean(moves))}
