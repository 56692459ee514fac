"""Contacts between the SoftArm and an obstacle of its scene, read from MuJoCo.

The preset's ``[obstacle]`` table names a scene geom (``obstacle.geom``) and a clearance.
:class:`ObstacleContacts` finds the arm's colliding geoms (every geom with a nonzero
``contype``/``conaffinity`` in the kinematic tree of the arm's ``base`` body) and answers two
questions on any ``MjData``:

* :meth:`ObstacleContacts.touching` -- is there a contact between an arm geom and the
  obstacle in ``data.contact``, i.e. MuJoCo's collision detection found them at a signed
  distance ``dist <= 0`` (touching or penetrating);
* :meth:`ObstacleContacts.distance` -- the smallest signed distance between an arm geom and
  the obstacle (``mujoco.mj_geomDistance``, capped at ``distmax``): what the learned free
  space keeps above the clearance.

:class:`WatchedArm` is a :class:`~cortexsim.robot.arm.SoftArm` that checks ``touching``
after every physics step (and records the gripper's path), so that a movement's collisions
are counted however briefly the arm grazes the obstacle.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from cortexsim.errors import ConfigError

from .arm import SoftArm

#: Distances are computed up to this far (m); farther reads as this.
DISTANCE_CAP = 0.2


class ObstacleContacts:
    """The arm's colliding geoms against the preset's obstacle geom, in ``model``."""

    def __init__(self, model: mujoco.MjModel, geom: str):
        if not geom:
            raise ConfigError("obstacle.geom", "this preset names no obstacle (set obstacle.geom to a geom "
                                               "of its scene)")
        self.model = model
        self.obstacle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        if self.obstacle < 0:
            raise ConfigError("obstacle.geom", f"the scene has no geom named {geom!r}")
        base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
        if base < 0:
            raise ConfigError("scene.mjcf", "the scene has no body named 'base' (the arm's root)")
        body = model.geom_bodyid
        collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
        self.arm_geoms = np.flatnonzero((model.body_rootid[body] == base) & collides)
        self._is_arm = np.zeros(model.ngeom, bool)
        self._is_arm[self.arm_geoms] = True

    def touching(self, data: mujoco.MjData) -> bool:
        """Whether ``data.contact`` holds a contact (signed distance <= 0) between the arm and the obstacle."""
        n = data.ncon
        if n == 0:
            return False
        g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
        hit = ((g1 == self.obstacle) & self._is_arm[g2]) | ((g2 == self.obstacle) & self._is_arm[g1])
        return bool(np.any(hit & (data.contact.dist[:n] <= 0)))

    def distance(self, data: mujoco.MjData, distmax: float = DISTANCE_CAP) -> float:
        """Smallest signed distance (m) between an arm geom and the obstacle, at most ``distmax``
        (negative: penetration).  Positions of ``data`` must be current (``mj_forward`` or
        ``mj_kinematics``)."""
        best = distmax
        for g in self.arm_geoms:
            best = min(best, mujoco.mj_geomDistance(self.model, data, int(g), self.obstacle, distmax, None))
        return float(best)


class WatchedArm(SoftArm):
    """A SoftArm that checks for obstacle contacts after every physics step.

    ``contacts_seen`` counts the physics steps that ended with the arm touching the
    obstacle since :meth:`clear_watch`; ``path`` holds the gripper position after every
    ``path_every``-th step (and the last one), for path lengths.
    """

    def __init__(self, preset: str | Path | dict[str, Any], path_every: int = 5):
        self.contacts: ObstacleContacts | None = None   # not watched while SoftArm's reset settles
        super().__init__(preset)
        self.contacts = ObstacleContacts(self.model, self.preset["obstacle"]["geom"])
        self.path_every = path_every
        self.clear_watch()

    def clear_watch(self) -> None:
        """Forget the contacts and the path recorded so far."""
        self.contacts_seen = 0
        self.path: list[np.ndarray] = [self.gripper_position()]
        self._steps = 0

    def step(self, duration: float | None = None) -> None:
        """As :meth:`SoftArm.step`, one physics step at a time, each followed by the contact check."""
        if self.contacts is None:
            super().step(duration)
            return
        n = 1 if duration is None else max(1, int(round(duration / self.model.opt.timestep)))
        for k in range(n):
            super().step(None)
            self.contacts_seen += self.contacts.touching(self.data)
            self._steps += 1
            if self._steps % self.path_every == 0 or k == n - 1:
                self.path.append(self.gripper_position())
