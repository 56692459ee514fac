"""A learned grasp: see the bar, move above it, orient the fingers, close, lift.

After the grasping task of Sarkar & Schulten (1995) and Hesselroth et al. (1994); the
task itself (world, views, trials, success) is :mod:`cortexsim.robot.grasp_task`.
A :class:`cortexsim.models.local_linear.LocalLinearMap` over the 4-D camera space of the
*object* ``x = (u1, v1, u2, v2)`` (the blue blob's centroid in both cameras) holds per unit
the joint set-points of the grasp and of the pre-grasp pose above it, ``theta_s``
(5 numbers: shoulder yaw, and shoulder pitch + elbow at the grasp and 6 cm above), their
Jacobian ``A_s`` (``y = theta_s + A_s (x - w_s)``), and a further 1-D output, the gripper
roll ``r_s + c_s . e``, linear in the seen orientation ``e = (cos 2a1, sin 2a1, cos 2a2,
sin 2a2)`` (``a_i``: the blob's principal axis in camera i; with ``feature_order=2`` also
their pairwise products: a second-order expansion of the roll in the features).  The wrist keeps
the hand vertical (:func:`cortexsim.robot.kinematics.hand_down`), and the integrating joint
servo (:class:`cortexsim.robot.servo.JointServo`) turns set-points into pressures.

**Learning by placing and looking** (hindsight): a training trial babbles a grasp pose on
the grasp manifold (hand vertical, finger centres 3 cm above the table; drawn by
:class:`PostureGenerator` from a random reach, azimuth and roll), puts the bar down where
the fingers are, across them (as if the arm had carried it there and let go), lifts the
arm to the look pose and looks: the seen ``(x, e)`` and the pose's set-points form one
observed pair, with no grasp attempted.  A second, slightly different placement gives the
displacement ``(dx, dy)`` for the Jacobians.  All updates (theta, A, the roll) spill over
to the winner's neighbours with the neural gas's rank cooperation of
``LocalLinearMap.learn``.  In training the arm's poses are set kinematically (as by a
perfect servo) and the bar is put in place directly, so a trial takes milliseconds; the
held-out grasps (:func:`cortexsim.robot.grasp_task.run_grasp`) run the full physics
(pressures, creep, hysteresis, drift, contacts).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from cortexsim.errors import ConfigError
from cortexsim.models.local_linear import LocalLinearMap

from ..arm import SoftArm
from ..grasp_task import (GRASP_HEIGHT, OBJECT_REGION, PRE_GRASP_RISE, ObjectPose, ObjectView, place_object,
                          see_object, view_from_look_pose)
from ..kinematics import ArmKinematics, hand_down, wrap_axis
from ..servo import JointServo
from ..vision import jpeg_round_trip

ROLL_RANGE = (-1.0, 1.0)    # babbled rolls (rad)
ROLL_LIMIT = 1.8            # planned and jittered rolls are clipped to +-this (rad)
N_OUT = 5                   # yaw, pitch, elbow (grasp), pitch, elbow (pre-grasp)


def expand_features(e: np.ndarray, order: int) -> np.ndarray:
    """``e`` (order 1) or ``e`` and its distinct pairwise products ``e_i e_j, i <= j`` (order 2)."""
    e = np.asarray(e, np.float64)
    if order == 1:
        return e
    if order != 2:
        raise ConfigError("feature_order", f"must be 1 or 2, got {order!r}")
    i, j = np.triu_indices(len(e))
    return np.concatenate([e, e[i] * e[j]])


class PostureGenerator(ArmKinematics):
    """Grasp poses on a kinematic copy of the arm: the designer's babbling on the grasp manifold.

    :meth:`babble` turns a reach (yaw, radius) into the map's five outputs with the hand
    vertical (:meth:`ArmKinematics.hand_down_pose`); it is never given an object.
    """

    def babble(self, yaw: float, radius: float, roll: float) -> np.ndarray:
        """The 5 map outputs: yaw, pitch and elbow at the grasp (finger centres
        :data:`~cortexsim.robot.grasp_task.GRASP_HEIGHT` above the table) and pitch and elbow
        :data:`~cortexsim.robot.grasp_task.PRE_GRASP_RISE` above it (``roll`` does not enter:
        the roll turns the hand about its vertical axis)."""
        p, e, _ = self.hand_down_pose(radius, GRASP_HEIGHT)
        p2, e2, _ = self.hand_down_pose(radius, GRASP_HEIGHT + PRE_GRASP_RISE, (p, e))
        return np.array([yaw, p, e, p2, e2])


class GraspController:
    """Object pixels -> grasp set-points and roll, learned by placing and looking.

    Parameters: ``n_units`` (N), ``n_steps`` (trials over which the schedules
    anneal), ``seed``; the other keyword arguments go to
    :class:`~cortexsim.models.local_linear.LocalLinearMap` (``lam``, ``epsilon``,
    ``coop_range``, ``theta_epsilon``, ``jacobian_epsilon``, ``aux_epsilon``).
    """

    def __init__(self, n_units: int = 60, n_steps: int = 400, seed: int = 0, feature_order: int = 2,
                 **map_kwargs: Any):
        kw = dict(lam=(6.0, 0.3), epsilon=(0.3, 0.02), coop_range=(10.0, 0.5), theta_epsilon=(0.8, 0.2),
                  jacobian_epsilon=(0.7, 0.1), aux_epsilon=(0.8, 0.1), aux_offset_scale=10.0)
        kw.update(map_kwargs)
        if feature_order not in (1, 2):
            raise ConfigError("feature_order", f"must be 1 or 2, got {feature_order!r}")
        self.feature_order = feature_order
        n_feat = len(expand_features(np.zeros(4), feature_order))
        self.map = LocalLinearMap(n_units, 4, N_OUT, cooperation="rank", n_steps=n_steps, random_state=seed,
                                  aux_dim=n_feat, **kw)
        self.seed = seed
        self.ready = False

    # ---------------------------------------------------------------- queries
    def plan(self, view: ObjectView, n_average: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """(pre-grasp, grasp) joint set-points for a seen object."""
        if not self.ready:
            raise RuntimeError("call initialize() before plan()")
        if not view.visible:
            raise ValueError("the object is not visible in both cameras")
        y = self.map.predict(np.asarray(view.pixels)[None, :], n_average)[0]
        roll = self.map.predict_aux(view.pixels, self.features(view), n_average)
        roll = float(np.clip(roll, -ROLL_LIMIT, ROLL_LIMIT))
        return hand_down(y[0], y[3], y[4], roll), hand_down(y[0], y[1], y[2], roll)

    def features(self, view: ObjectView) -> np.ndarray:
        """The roll output's inputs: the seen orientation features (and their products, order 2)."""
        return expand_features(view.features, self.feature_order)

    # --------------------------------------------------------------- learning
    def _place_and_look(self, arm: SoftArm, gen: PostureGenerator, yaw: float, radius: float, roll: float
                        ) -> tuple[ObjectView, np.ndarray]:
        y = gen.babble(yaw, radius, roll)
        centre, closing = gen.grasp_geometry(hand_down(y[0], y[1], y[2], roll))
        # The bar lies across the fingers, where they were (hindsight: as if put down there).
        place_object(arm, ObjectPose(float(centre[0]), float(centre[1]), wrap_axis(closing + math.pi / 2)))
        return view_from_look_pose(arm), y

    def _babble_command(self, rng: np.random.Generator) -> tuple[float, float, float]:
        r = rng.uniform(*OBJECT_REGION["radius"])
        yaw = rng.uniform(*OBJECT_REGION["azimuth"])
        return yaw, r, rng.uniform(*ROLL_RANGE)

    def initialize(self, arm: SoftArm, rng: np.random.Generator, n_looks: int = 20) -> None:
        """Size the prototypes' box from ``n_looks`` babbled placements (not learning trials)."""
        gen = PostureGenerator(arm)
        views, outs = [], []
        for _ in range(n_looks):
            v, y = self._place_and_look(arm, gen, *self._babble_command(rng))
            if v.visible:
                views.append(v.pixels)
                outs.append(y)
        if len(views) < 2:
            raise RuntimeError("the cameras did not see the bar in the initial placements")
        lo, hi = np.min(views, axis=0), np.max(views, axis=0)
        init = np.random.default_rng([self.seed, 3])
        self.map.initialize(init.uniform(lo, hi, (self.map.n_units, 4)), np.mean(outs, axis=0),
                            np.zeros((N_OUT, 4)), aux=0.0)
        self.ready = True

    def train_trial(self, arm: SoftArm, rng: np.random.Generator, gen: PostureGenerator | None = None,
                    jitter: tuple[float, float, float] = (0.03, 0.015, 0.1)) -> bool:
        """One place-and-look trial (two nearby placements); returns False if the bar was not seen.

        The arm's joints are set kinematically (no dynamics): ``arm.reset`` before using it
        physically again (as :func:`cortexsim.robot.grasp_task.run_grasp` does).
        """
        if not self.ready:
            raise RuntimeError("call initialize() before train_trial()")
        gen = PostureGenerator(arm) if gen is None else gen
        yaw, r, roll = self._babble_command(rng)
        v1, y1 = self._place_and_look(arm, gen, yaw, r, roll)
        d = rng.normal(0.0, 1.0, 3) * jitter
        roll2 = float(np.clip(roll + d[2], -ROLL_LIMIT, ROLL_LIMIT))
        v2, y2 = self._place_and_look(arm, gen, yaw + d[0], r + d[1], roll2)
        if not v1.visible:
            return False
        dx = dy = None
        if v2.visible:
            dx, dy = v2.pixels - v1.pixels, y2 - y1
        self.map.learn(v1.pixels, x0=v1.pixels, y0=y1, dx=dx, dy=dy, aux_features=self.features(v1),
                       aux_target=roll)
        return True

    # ------------------------------------------------------------- execution
    def grasp(self, arm: SoftArm, servo: JointServo, frames: list | None = None,
              observer: Callable[[str], None] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Look, plan, open, pre-grasp, descend, close, lift; returns (pre-grasp, grasp) set-points.

        ``frames``: if a list, (label, left camera frame) pairs are appended.
        ``observer``: called with each stage's label ("seen", "above, oriented",
        "descended", "closed", "lifted"), e.g. to record ground truth for evaluation.
        The arm is expected at the look pose, the gripper's state anything.
        """
        def snap(label: str) -> None:
            if frames is not None:
                frames.append((label, jpeg_round_trip(arm.cameras.render(arm.data)[0],
                                                      arm.preset["cameras"]["jpeg_quality"])))
            if observer is not None:
                observer(label)

        view = see_object(arm)
        snap("seen")
        q_pre, q_grasp = self.plan(view)
        arm.open_gripper()
        # In small steps: one jump from the look pose lets the fast distal joints swing the
        # fingers through the bar before the shoulder arrives.
        servo.move_along(arm.encoder_angles(), q_pre)
        snap("above, oriented")
        servo.move_along(q_pre, q_grasp)
        snap("descended")
        arm.close_gripper()
        arm.settle(2.0, 1e-3)
        arm.step(1.0)
        snap("closed")
        servo.move_along(q_grasp, q_pre)
        arm.step(1.0)
        snap("lifted")
        return q_pre, q_grasp

    # ----------------------------------------------------------- persistence
    def get_state(self) -> dict[str, np.ndarray]:
        """The map's arrays (see :meth:`LocalLinearMap.get_state`)."""
        return {k: np.asarray(v) for k, v in self.map.get_state().items()}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Load the arrays of :meth:`get_state` (the controller is then ready to plan)."""
        self.map.set_state({k: (v if np.ndim(v) else v.item()) for k, v in state.items()})
        self.ready = True
