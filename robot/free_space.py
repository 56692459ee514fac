"""The SoftArm's free workspace: explored by random commands, learned by a TRN, and the exact reference.

As the "computer mouse" of Schulten & Zeller's Fig. 2 explores its room by a random walk,
the arm explores by random pressure commands, each held for ``hold_time`` (it does not wait
to settle: the gripper sweeps continuously).  Every ``sample_time`` the gripper's position,
the joint encoders and the arm's distance to the obstacle
(:meth:`cortexsim.robot.obstacles.ObstacleContacts.distance`) are recorded, and whether the
arm touched the obstacle in that interval (MuJoCo's contacts, checked every physics step).
A topology representing network (neural gas + competitive Hebbian rule, Martinetz &
Schulten 1994) learns the positions that were collision-free, with the preset's clearance,
in camera coordinates ``(u1, v1, u2, v2)``: the marker's projection into both cameras
(:func:`cortexsim.robot.cameras.project_points`; rendering every sample would cost 0.1 s
each).  Its graph is the induced Delaunay triangulation of the free space the arm visited.
Start and target poses are where the arm comes to rest (:func:`resting_poses`).

The reference for path lengths does not learn: :func:`reference_shortest_path` searches a
fine grid of the driven joints' configurations, free where MuJoCo's distance between arm
and obstacle is positive, for the gripper's shortest path (Dijkstra over the 26
neighbours of each cell, weights the gripper's 3-D displacement).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from cortexsim.models.trn import TopologyRepresentingNetwork

from .cameras import project_points
from .obstacles import ObstacleContacts, WatchedArm


@dataclass(frozen=True)
class Exploration:
    """What the random exploration saw, one row per sample.

    ``positions`` (n, 3) gripper positions (m), ``joints`` (n, 5) encoder angles (rad),
    ``distance`` (n,) the arm's distance to the obstacle (m), ``touched`` (n,) whether it
    touched the obstacle since the previous sample, ``pixels`` (n, 4) the marker's projection.
    """

    positions: np.ndarray
    joints: np.ndarray
    distance: np.ndarray
    touched: np.ndarray
    pixels: np.ndarray

    def free(self, clearance: float) -> np.ndarray:
        """Samples with no contact since the previous one and at least ``clearance`` from the obstacle."""
        return ~self.touched & (self.distance >= clearance)


def stereo_projection(arm: WatchedArm, points: np.ndarray) -> np.ndarray:
    """``(u1, v1, u2, v2)`` of world points ``(n, 3)`` in the preset's two cameras."""
    c = arm.preset["cameras"]
    m, d = arm.model, arm.data
    return np.concatenate([project_points(m, d, m.camera(name).id, points, c["width"], c["height"])
                           for name in c["names"]], axis=-1)


def triangulate(arm: WatchedArm, pixels: np.ndarray) -> np.ndarray:
    """The world point whose projections best fit ``(u1, v1, u2, v2)`` (linear least squares).

    Each camera (centre ``c``, rotation ``R``, focal length ``f``) gives two equations linear in
    ``p``: with ``(x, y, z) = R^T (p - c)``, ``(u - W/2)(-z) - f x = 0`` and ``(v - H/2)(-z) + f y = 0``.
    """
    from .cameras import camera_frame, focal_length_px
    c = arm.preset["cameras"]
    rows, rhs = [], []
    px = np.asarray(pixels, np.float64)
    for k, name in enumerate(c["names"]):
        cam = arm.model.camera(name).id
        pos, rot = camera_frame(arm.model, arm.data, cam)
        f = focal_length_px(arm.model, cam, c["height"])
        du, dv = px[2 * k] - c["width"] / 2.0, px[2 * k + 1] - c["height"] / 2.0
        ex, ey, ez = rot[:, 0], rot[:, 1], rot[:, 2]
        for a in (-du * ez - f * ex, -dv * ez + f * ey):
            rows.append(a)
            rhs.append(a @ pos)
    sol, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    return sol


def explore(arm: WatchedArm, pressure_box: np.ndarray, n_commands: int, hold_time: float,
            sample_time: float, rng: np.random.Generator) -> Exploration:
    """Random commands uniform in ``pressure_box`` (bar, per driven DoF), each held ``hold_time`` s,
    sampled every ``sample_time`` s (see the module docstring)."""
    box = np.asarray(pressure_box, np.float64)
    mean = None if arm.fixed_compliance else np.full(len(box), np.mean(arm.pressure_range))
    per_hold = max(1, int(round(hold_time / sample_time)))
    pos, q, dist, touched = [], [], [], []
    for _ in range(n_commands):
        arm.command(mean, rng.uniform(box[:, 0], box[:, 1]))
        for _ in range(per_hold):
            before = arm.contacts_seen
            arm.step(sample_time)
            pos.append(arm.gripper_position())
            q.append(arm.encoder_angles())
            dist.append(arm.contacts.distance(arm.data))
            touched.append(arm.contacts_seen > before)
    positions = np.array(pos)
    return Exploration(positions, np.array(q), np.array(dist), np.array(touched, bool),
                       stereo_projection(arm, positions))


@dataclass(frozen=True)
class RestingPoses:
    """Poses the arm holds: ``positions`` (n, 3) m, ``joints`` (n, 5) rad, ``pixels`` (n, 4), ``distance`` (n,) m."""

    positions: np.ndarray
    joints: np.ndarray
    pixels: np.ndarray
    distance: np.ndarray


def resting_poses(preset: dict, pressure_box: np.ndarray, n_commands: int, rng: np.random.Generator) -> RestingPoses:
    """Where the nominal arm (no drift, hysteresis or creep: :func:`cortexsim.robot.targets.nominal_preset`)
    comes to rest for random commands uniform in ``pressure_box``, one after another.

    These are the start and target poses: an exploration sample is a pose passed in a swing,
    whose held shoulder pitch (not driven) is not the one the arm rests at there, so it may lie
    ~1 cm off every pose the arm can hold.
    """
    from .targets import nominal_preset
    arm = WatchedArm(nominal_preset(preset))
    box = np.asarray(pressure_box, np.float64)
    mean = None if arm.fixed_compliance else np.full(len(box), np.mean(arm.pressure_range))
    pos, q, dist = [], [], []
    for _ in range(n_commands):
        arm.command(mean, rng.uniform(box[:, 0], box[:, 1]))
        arm.settle(max_time=3.0, tolerance=1e-4)
        pos.append(arm.gripper_position())
        q.append(arm.encoder_angles())
        dist.append(arm.contacts.distance(arm.data))
    positions = np.array(pos)
    out = RestingPoses(positions, np.array(q), stereo_projection(arm, positions), np.array(dist))
    arm.close()
    return out


def learn_free_space(pixels: np.ndarray, n_units: int, n_epochs: int, seed: int) -> TopologyRepresentingNetwork:
    """A TRN of ``n_units`` over the free samples' camera coordinates, ``n_epochs`` passes in a
    seeded random order (the exploration's samples replayed; the schedules anneal over all)."""
    x = np.asarray(pixels, np.float32)
    rng = np.random.default_rng([seed, 31])
    stream = np.concatenate([x[rng.permutation(len(x))] for _ in range(n_epochs)])
    trn = TopologyRepresentingNetwork(n_units, lam=(10.0, 0.01), epsilon=(0.5, 0.005),
                                      lifetime=(20.0, 2.0 * n_units), n_steps=len(stream),
                                      init=x[rng.choice(len(x), n_units, replace=False)], random_state=seed)
    trn.partial_fit(stream)
    return trn


class JointGrid:
    """Configurations of the driven joints on a grid, with the gripper position and obstacle
    distance of each (the held joints at ``held``: the explored mean)."""

    def __init__(self, arm: WatchedArm, ranges: np.ndarray, step: float, held: np.ndarray):
        m = arm.model
        data = mujoco.MjData(m)
        data.qpos[:] = arm.data.qpos
        ids = [m.joint(n).id for n in arm.driven_joints]
        all_ids = [m.joint(n).id for n in ("shoulder_yaw", "shoulder_pitch", "elbow", "wrist", "gripper_roll")]
        data.qpos[m.jnt_qposadr[all_ids]] = held
        self.axes = [np.arange(lo, hi + 0.5 * step, step) for lo, hi in np.asarray(ranges, np.float64)]
        self.shape = tuple(len(a) for a in self.axes)
        self.step = step
        self._graph = None
        grid = np.stack(np.meshgrid(*self.axes, indexing="ij"), axis=-1).reshape(-1, len(ids))
        site = m.site("gripper_site").id
        contacts = ObstacleContacts(m, arm.preset["obstacle"]["geom"])
        self.configs = grid
        self.positions = np.empty((len(grid), 3))
        self.distance = np.empty(len(grid))
        adr = m.jnt_qposadr[ids]
        for k, q in enumerate(grid):
            data.qpos[adr] = q
            mujoco.mj_kinematics(m, data)
            self.positions[k] = data.site_xpos[site]
            self.distance[k] = contacts.distance(data)

    def free_graph(self):
        """The free cells' 26-neighbour graph (scipy CSR), weights the gripper's displacement (m)."""
        if self._graph is None:
            free = self.distance > 0
            index = np.arange(free.size).reshape(self.shape)
            rows, cols, vals = [], [], []
            for off in itertools.product((-1, 0, 1), repeat=len(self.shape)):
                if off <= (0,) * len(off):      # each of the 13 forward directions once
                    continue
                a = index[tuple(slice(max(0, -o), n - max(0, o)) for o, n in zip(off, self.shape))].ravel()
                b = index[tuple(slice(max(0, o), n - max(0, -o)) for o, n in zip(off, self.shape))].ravel()
                ok = free[a] & free[b]
                rows.append(a[ok])
                cols.append(b[ok])
                vals.append(np.linalg.norm(self.positions[a[ok]] - self.positions[b[ok]], axis=1) + 1e-12)
            self._graph = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                     shape=(free.size, free.size)).tocsr()
        return self._graph

    def nearest(self, q: np.ndarray) -> int:
        """The grid cell nearest the configuration ``q`` (driven joints)."""
        idx = [int(np.clip(np.rint((v - a[0]) / self.step), 0, len(a) - 1)) for v, a in zip(q, self.axes)]
        return int(np.ravel_multi_index(idx, self.shape))


def reference_shortest_path(grid: JointGrid, q_start: np.ndarray, p_start: np.ndarray, q_goal: np.ndarray,
                            p_goal: np.ndarray) -> float:
    """Length (m) of the gripper's shortest path through collision-free grid cells (distance > 0)
    from ``q_start`` to ``q_goal`` (driven joints), plus the legs from the true end points
    ``p_start``/``p_goal`` to their cells' gripper positions; ``inf`` if none connects them."""
    free = grid.distance > 0
    s, t = grid.nearest(q_start), grid.nearest(q_goal)
    if not (free[s] and free[t]):
        return float("inf")
    d = dijkstra(grid.free_graph(), directed=False, indices=s)[t]
    return float(d + np.linalg.norm(grid.positions[s] - p_start) + np.linalg.norm(grid.positions[t] - p_goal))
