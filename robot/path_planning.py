"""Plan a path around an obstacle on the learned free-space graph, and follow it with the arm.

Schulten & Zeller's Fig. 2 in the SoftArm's workspace: the graph of a topology
representing network trained on the collision-free gripper positions
(:mod:`cortexsim.robot.free_space`) is the induced Delaunay triangulation of the free space,
so its shortest path (:func:`cortexsim.graph.shortest_path`, Dijkstra on edge lengths in
camera coordinates) from the unit nearest the gripper to the unit nearest the target runs
around the obstacle.  Its units, thinned where the path is straight (:func:`plan_waypoints`),
are the waypoints.

The arm follows them with the model-based controller (:mod:`cortexsim.robot.controllers.dls`:
it needs 3-D points, so each waypoint is triangulated from its two camera coordinates,
:func:`cortexsim.robot.free_space.triangulate`).  Per waypoint: the damped-least-squares IK
from the current pose, then ``waypoint_moves`` steps of the joint servo
``theta <- theta + k (q* - q)`` continued from the last command (the holding offsets of
gravity and friction change little between neighbouring waypoints), each settling at most
``waypoint_settle`` s.  At the target the same servo continues for the DLS preset's ``n_corrections`` moves, each
seen by the cameras, its IK re-solved from where it ended up to ``final_attempts`` times (the
held shoulder pitch sags with the pose, which one IK solution cannot know) until within
``tolerance_px``.  A *direct* reach is that final reach alone, from the start.  (The DLS
controller's own reach starts from the unloaded equilibrium, a jump of 5-40 px that near an
obstacle would swing the arm into it; continuing from the last command moves it by the
servo's correction only.)

:class:`WatchedPlant` is the controllers' plant on a :class:`~cortexsim.robot.obstacles.WatchedArm`:
every physics step is checked for a contact with the obstacle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from cortexsim.graph import path_length, shortest_path

from .controllers.dls import DLSController
from .controllers.plant import ArmPlant, pixel_error
from .free_space import triangulate
from .obstacles import WatchedArm


class WatchedPlant(ArmPlant):
    """:class:`ArmPlant` whose arm is a :class:`WatchedArm` (obstacle contacts and the gripper's path)."""

    def __init__(self, preset: dict[str, Any], pressure_box: np.ndarray, seed: int = 0,
                 settle_time: float = 2.5, settle_tolerance: float = 2e-3, cameras: bool = True):
        super().__init__(preset, pressure_box, seed, settle_time, settle_tolerance, cameras)
        self.arm.close()
        self.arm = WatchedArm(preset)
        self.arm.reset(seed)
        self.arm.clear_watch()


@dataclass(frozen=True)
class FollowSettings:
    """How the arm follows a planned path (see the module docstring)."""

    max_step: float = 12.0        # px: waypoints at most this far apart in camera coordinates
    deviation: float = 1.0        # px: how far a chord between waypoints may leave the path's units
    waypoint_moves: int = 2
    waypoint_settle: float = 1.0  # s
    final_attempts: int = 3
    tolerance_px: float = 0.5


def plan_waypoints(units: np.ndarray, edges: np.ndarray, start_px: np.ndarray, goal_px: np.ndarray,
                   max_step: float, deviation: float = 1.0) -> np.ndarray:
    """Waypoints (m, D) from ``start_px`` to ``goal_px`` along the graph's shortest path, the goal
    last; empty if the graph does not connect them.

    The path's units are thinned without cutting corners: from each waypoint the next is the
    farthest unit of the path at most ``max_step`` away such that every unit skipped lies
    within ``deviation`` of the chord (so a chord never leaves the path's units by more than
    that, whatever the obstacle's shape).
    """
    path, length = shortest_path(units, edges, np.asarray(start_px, np.float64), np.asarray(goal_px, np.float64))
    if not np.isfinite(length):
        return np.zeros((0, units.shape[1]))
    pts = np.vstack([np.asarray(start_px, np.float64), units[path], np.asarray(goal_px, np.float64)])
    kept, i = [], 0
    while i < len(pts) - 1:
        j = i + 1
        for k in range(i + 2, len(pts)):
            if np.linalg.norm(pts[k] - pts[i]) > max_step or _max_deviation(pts[i], pts[k], pts[i + 1:k]) > deviation:
                break
            j = k
        kept.append(pts[j])
        i = j
    return np.array(kept)


def _max_deviation(a: np.ndarray, b: np.ndarray, between: np.ndarray) -> float:
    """Largest distance of the points ``between`` from the segment a-b."""
    d = b - a
    t = np.clip((between - a) @ d / max(float(d @ d), 1e-300), 0.0, 1.0)
    return float(np.max(np.linalg.norm(between - (a + t[:, None] * d), axis=1)))


@dataclass
class Movement:
    """One reach (direct or planned): contacts, final error and the gripper's path."""

    contact_steps: int
    final_px: float
    path_m: float
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    trail: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def collided(self) -> bool:
        return self.contact_steps > 0


class PathFollower:
    """Moves a :class:`WatchedPlant` to targets, directly or along waypoints, with the DLS controller."""

    def __init__(self, controller: DLSController, plant: WatchedPlant, follow: FollowSettings):
        self.controller, self.plant, self.follow = controller, plant, follow
        self.last_command = np.zeros(plant.n_outputs)   # a reset arm holds zero differences

    def _command(self, q_star: np.ndarray) -> np.ndarray:
        """The servo's next command towards ``q_star``, continued from the last one, clipped."""
        arm = self.plant.arm
        cmd = self.controller.servo.correct(self.last_command, q_star, arm.driven_encoder_angles())
        self.last_command = self.plant.clip(cmd)
        return self.last_command

    def _servo_to(self, point: np.ndarray) -> None:
        arm, f = self.plant.arm, self.follow
        q_star = self.controller.solve_ik(arm, point)
        for _ in range(f.waypoint_moves):
            cmd = self._command(q_star)
            arm.command(None if arm.fixed_compliance else np.full(len(cmd), np.mean(arm.pressure_range)), cmd)
            arm.settle(f.waypoint_settle, self.plant.settle_tolerance)

    def _final(self, target_px: np.ndarray, target_pos: np.ndarray) -> float:
        """IK, then the preset's number of servo moves, each seen by the cameras; again from where
        it ended (IK re-solved) up to ``final_attempts`` times, until within ``tolerance_px``."""
        err = float("nan")
        n_moves = max(1, self.controller.settings["controller"]["n_corrections"])
        for _ in range(self.follow.final_attempts):
            q_star = self.controller.solve_ik(self.plant.arm, target_pos)
            for _ in range(n_moves):
                _, obs = self.plant.move(self._command(q_star))
                err = pixel_error(obs.pixels, target_px) if obs.visible else float("nan")
                if np.isfinite(err) and err <= self.follow.tolerance_px:
                    return err
        return err

    def reach(self, target_px: np.ndarray, target_pos: np.ndarray, waypoints: np.ndarray | None = None) -> Movement:
        """Reach the target, through ``waypoints`` (camera coordinates, the target last) if given."""
        arm = self.plant.arm
        arm.clear_watch()
        wps = np.zeros((0, 4)) if waypoints is None else np.asarray(waypoints, np.float64)
        for w in wps[:-1]:
            self._servo_to(triangulate(arm, w))
        err = self._final(target_px, target_pos)
        trail = np.array(arm.path)
        return Movement(arm.contacts_seen, err, path_length(trail), wps, trail)

    def snapshot(self) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The arm's whole state and the last command, to start two movements from the same place."""
        return self.plant.arm.get_state(), self.last_command.copy()

    def restore(self, snap: tuple[dict[str, np.ndarray], np.ndarray]) -> None:
        self.plant.arm.set_state(snap[0])
        self.last_command = snap[1].copy()


def segment_crosses_box(model: mujoco.MjModel, data: mujoco.MjData, geom: int, a: np.ndarray,
                        b: np.ndarray, inflate: float = 0.0) -> bool:
    """Whether the segment a-b meets the box geom ``geom`` (half sizes grown by ``inflate``): the
    slab test in the box's frame."""
    c, R = data.geom_xpos[geom], data.geom_xmat[geom].reshape(3, 3)
    half = model.geom_size[geom] + inflate
    pa, pb = (np.asarray(a) - c) @ R, (np.asarray(b) - c) @ R
    d = pb - pa
    t0, t1 = 0.0, 1.0
    for k in range(3):
        if abs(d[k]) < 1e-12:
            if abs(pa[k]) > half[k]:
                return False
            continue
        lo, hi = sorted(((-half[k] - pa[k]) / d[k], (half[k] - pa[k]) / d[k]))
        t0, t1 = max(t0, lo), min(t1, hi)
        if t0 > t1:
            return False
    return True


def occluded(arm: WatchedArm, point: np.ndarray, geom_group: int = 2) -> bool:
    """Whether a geom of ``geom_group`` (the obstacle's) hides ``point`` from either camera (a ray cast)."""
    m, d = arm.model, arm.data
    groups = np.zeros(6, np.uint8)
    groups[geom_group] = 1
    hit = np.zeros(1, np.int32)
    for name in arm.preset["cameras"]["names"]:
        cam = m.camera(name).id
        start = d.cam_xpos[cam].copy()
        vec = np.asarray(point, np.float64) - start
        dist = mujoco.mj_ray(m, d, start, vec, groups, 1, -1, hit)
        if 0 <= dist < 1.0:    # vec spans camera to point: a hit before 1 is in between
            return True
    return False


def summarize_pairs(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The figure's numbers from the per-pair records (final errors over the movements the
    cameras saw at the end; ``n_final_unseen`` counts the others)."""
    def arr(key: str) -> np.ndarray:
        return np.array([r[key] for r in records], np.float64)

    def seen_mean(a: np.ndarray) -> float:
        return float(np.mean(a[np.isfinite(a)])) if np.isfinite(a).any() else float("nan")
    planned_px = arr("planned_final_px")
    ratio = arr("planned_path_mm") / arr("reference_path_mm")
    ratio = ratio[np.isfinite(ratio)]
    return {
        "n_pairs": len(records),
        "collisions_direct": int(sum(r["direct_collided"] for r in records)),
        "collisions_planned": int(sum(r["planned_collided"] for r in records)),
        "mean_final_px": seen_mean(planned_px),
        "p90_final_px": float(np.percentile(planned_px[np.isfinite(planned_px)], 90))
        if np.isfinite(planned_px).any() else float("nan"),
        "n_final_unseen": int(np.sum(~np.isfinite(planned_px))),
        "mean_final_px_direct": seen_mean(arr("direct_final_px")),
        "n_final_unseen_direct": int(np.sum(~np.isfinite(arr("direct_final_px")))),
        "mean_final_mm": float(np.mean(arr("planned_final_mm"))),
        "path_length_ratio": float(np.mean(ratio)) if ratio.size else float("nan"),
        "path_length_ratio_max": float(np.max(ratio)) if ratio.size else float("nan"),
        "planned_to_straight_ratio": float(np.mean(arr("planned_path_mm") / arr("straight_mm"))),
        "reference_to_straight_ratio": float(np.mean(arr("reference_path_mm") / arr("straight_mm"))),
    }


__all__ = ["FollowSettings", "Movement", "PathFollower", "WatchedPlant", "occluded", "plan_waypoints",
           "segment_crosses_box", "summarize_pairs"]
