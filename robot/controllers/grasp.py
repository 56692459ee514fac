"""A learned grasp: see the bar, move above it, orient the fingers, close, lift.

After the seed's grasping task (Sarkar & Schulten 1995; Hesselroth et al. 1994):
a :class:`cortexsim.models.local_linear.LocalLinearMap` over the 4-D camera space
of the *object* ``x = (u1, v1, u2, v2)`` (the blue blob's centroid in both
cameras) holds per unit the joint set-points of the grasp and of the pre-grasp
pose above it, ``theta_s`` (5 numbers: shoulder yaw, and shoulder pitch + elbow
at the grasp and 6 cm above), their Jacobian ``A_s``, and a further 1-D output,
the gripper roll, ``r_s + c_s . e``, a linear function of the seen orientation
``e = (cos 2a1, sin 2a1, cos 2a2, sin 2a2)`` (``a_i``: the blob's principal axis
in camera i).  The wrist keeps the hand vertical (``wrist = pi - pitch - elbow``,
a fixed posture synergy of this kinematics, whose pitch axes are parallel), and
an integrating joint servo on the encoders turns set-points into pressures.

What the controller sees: camera frames (:func:`see_object`), encoders, finger
encoders; it sends pressures.  Ground truth (:func:`object_pose`,
:func:`grasp_geometry`) serves the trial set-up and the evaluation only.

**Learning by placing and looking** (hindsight): a training trial babbles a
grasp pose on the grasp manifold (hand vertical, finger centres 3 cm above the
table; drawn by :class:`PostureGenerator` from a random reach, azimuth and roll),
puts the bar down where the fingers are, across them (as if the arm had
carried it there and let go), lifts the arm to the look pose and looks: the
seen ``(x, e)`` and the pose's set-points form one observed pair.  A second,
slightly different placement gives the displacement ``(dx, dy)`` for the
Jacobians.  All updates (theta, A, the roll) spill over to the winner's
neighbours with the neural gas's rank cooperation of ``LocalLinearMap.learn``.
In training the arm's poses are set kinematically (as by a perfect servo) and
the bar is put in place directly, to keep a trial to a few milliseconds; the
held-out grasps run the full physics (pressures, creep, hysteresis, drift,
contacts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import mujoco
import numpy as np
from scipy.optimize import least_squares

from cortexsim.errors import ConfigError
from cortexsim.models.local_linear import LocalLinearMap

from ..arm import SoftArm
from ..scene import DOF_NAMES, joint_muscles
from ..vision import BLUE, ColourThreshold, jpeg_round_trip, locate_object

#: Grasp centre (between the finger pads) along the gripper axis from the gripper body (m).
GRASP_OFFSET = 0.09
#: Arm raised and drawn back: the cameras see the whole table (shoulder yaw, pitch, elbow, wrist, roll).
LOOK_POSE = np.array([0.0, -0.3, 0.4, 0.5, 0.0])
BAR_HALF_HEIGHT = 0.02      # the bar lies on the table: centre at z = 0.02
GRASP_HEIGHT = 0.03         # finger centres this high above the table when grasping
PRE_GRASP_RISE = 0.06       # the pre-grasp (and lift) pose is this much higher
#: Held-out and training objects: grasp radius (m), azimuth (rad) and yaw relative to the
#: tangent of the azimuth circle (rad): the roll stays within its range without a branch cut.
OBJECT_REGION = {"radius": (0.30, 0.50), "azimuth": (-0.45, 0.45), "yaw": (-0.9, 0.9)}
ROLL_RANGE = (-1.0, 1.0)    # babbled rolls (rad)
N_OUT = 5                   # yaw, pitch, elbow (grasp), pitch, elbow (pre-grasp)


@dataclass(frozen=True)
class ObjectPose:
    """Ground truth of the bar lying on the table: centre (x, y) in m and yaw of its long axis (rad)."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class ObjectView:
    """What the cameras show of the object: centroids (u1, v1, u2, v2) and principal-axis angles."""

    pixels: np.ndarray
    angles: np.ndarray
    visible: bool

    @property
    def features(self) -> np.ndarray:
        """Orientation features (cos 2a1, sin 2a1, cos 2a2, sin 2a2): continuous in the axis angle."""
        return orientation_features(self.angles)


def orientation_features(angles: np.ndarray) -> np.ndarray:
    """``(cos 2a, sin 2a)`` per camera: an axis angle (modulo pi) without a discontinuity."""
    a = 2.0 * np.asarray(angles, np.float64)
    return np.stack([np.cos(a), np.sin(a)], axis=-1).reshape(-1)


def expand_features(e: np.ndarray, order: int) -> np.ndarray:
    """``e`` (order 1) or ``e`` and its distinct pairwise products ``e_i e_j, i <= j`` (order 2)."""
    e = np.asarray(e, np.float64)
    if order == 1:
        return e
    if order != 2:
        raise ConfigError("feature_order", f"must be 1 or 2, got {order!r}")
    i, j = np.triu_indices(len(e))
    return np.concatenate([e, e[i] * e[j]])


def wrap_axis(angle: float) -> float:
    """An axis angle folded into [-pi/2, pi/2)."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


# --------------------------------------------------------------------- the world
def _bar_qpos(arm: SoftArm) -> int:
    j = mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_JOINT, "bar_free")
    if j < 0:
        raise ConfigError("scene.mjcf", "the scene has no bar (use scenes/softarm_grasp.toml)")
    return int(arm.model.jnt_qposadr[j])


def place_object(arm: SoftArm, pose: ObjectPose) -> None:
    """Put the bar at rest on the table at ``pose`` (the experimenter's hand, not the controller's)."""
    a = _bar_qpos(arm)
    d = arm.data
    d.qpos[a:a + 3] = [pose.x, pose.y, BAR_HALF_HEIGHT]
    d.qpos[a + 3:a + 7] = [math.cos(pose.yaw / 2), 0.0, 0.0, math.sin(pose.yaw / 2)]
    dof = int(arm.model.jnt_dofadr[mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_JOINT, "bar_free")])
    d.qvel[dof:dof + 6] = 0.0
    mujoco.mj_forward(arm.model, d)


def object_pose(arm: SoftArm) -> tuple[ObjectPose, float]:
    """Ground truth: the bar's pose and its centre's height (m); for evaluation only."""
    a = _bar_qpos(arm)
    q = arm.data.qpos
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q[a + 3:a + 7])
    axis = R.reshape(3, 3)[:, 0]
    return ObjectPose(float(q[a]), float(q[a + 1]), math.atan2(axis[1], axis[0])), float(q[a + 2])


def sample_object_pose(rng: np.random.Generator, region: dict[str, tuple[float, float]] = OBJECT_REGION
                       ) -> ObjectPose:
    """A random bar pose: grasp radius, azimuth and yaw relative to the azimuth's tangent."""
    r = rng.uniform(*region["radius"])
    az = rng.uniform(*region["azimuth"])
    yaw = az + math.pi / 2 + rng.uniform(*region["yaw"])
    return ObjectPose(r * math.cos(az), r * math.sin(az), wrap_axis(yaw))


def see_object(arm: SoftArm, threshold: ColourThreshold = BLUE) -> ObjectView:
    """Render both cameras (JPEG round trip) and find the blue object in each."""
    quality = arm.preset["cameras"]["jpeg_quality"]
    frames = [jpeg_round_trip(f, quality) for f in arm.cameras.render(arm.data)]
    dets = [locate_object(f, threshold) for f in frames]
    return ObjectView(np.array([v for d in dets for v in (d.u, d.v)]), np.array([d.angle for d in dets]),
                      all(d.visible for d in dets))


# ---------------------------------------------------------------- kinematics
def hand_down(yaw: float, pitch: float, elbow: float, roll: float) -> np.ndarray:
    """All five joint set-points with the hand vertical (``wrist = pi - pitch - elbow``)."""
    return np.array([yaw, pitch, elbow, math.pi - pitch - elbow, roll])


class PostureGenerator:
    """Grasp poses on a kinematic copy of the arm (babbling and ground-truth geometry).

    ``pose(yaw, radius, height)`` gives the pitch and elbow that put the grasp
    centre at that horizontal radius and height with the hand vertical; it is
    the designer's way of babbling on the grasp manifold, never given an object.
    """

    def __init__(self, arm: SoftArm):
        self.model = arm.model
        self.data = mujoco.MjData(arm.model)
        self.data.qpos[:] = arm.data.qpos
        self._adr = arm._qpos_adr
        self._range = np.array([arm.model.jnt_range[j] for j in arm._joint_ids])
        self._gripper = arm.model.body("gripper").id

    def grasp_geometry(self, q: np.ndarray) -> tuple[np.ndarray, float]:
        """Grasp centre (m) and the yaw of the finger-closing axis (rad, modulo pi) for joint angles q."""
        self.data.qpos[self._adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        R = self.data.xmat[self._gripper].reshape(3, 3)
        centre = self.data.xpos[self._gripper] + R[:, 2] * GRASP_OFFSET
        return centre, wrap_axis(math.atan2(R[1, 0], R[0, 0]))

    def pitch_elbow(self, radius: float, height: float, start: tuple[float, float] = (1.3, 1.4)
                    ) -> tuple[float, float, float]:
        """(pitch, elbow, residual m) putting the hand-down grasp centre at (radius, height)."""
        lo, hi = self._range[1:3, 0], self._range[1:3, 1]

        def res(p):
            c, _ = self.grasp_geometry(hand_down(0.0, p[0], p[1], 0.0))
            return [c[0] - radius, c[2] - height]

        s = least_squares(res, np.clip(start, lo, hi), bounds=(lo, hi), xtol=1e-10, ftol=1e-10)
        return float(s.x[0]), float(s.x[1]), float(np.max(np.abs(res(s.x))))

    def babble(self, yaw: float, radius: float, roll: float) -> np.ndarray:
        """The 5 map outputs (yaw, pitch, elbow at the grasp, pitch, elbow above it) and the roll."""
        p, e, _ = self.pitch_elbow(radius, GRASP_HEIGHT)
        p2, e2, _ = self.pitch_elbow(radius, GRASP_HEIGHT + PRE_GRASP_RISE, (p, e))
        return np.array([yaw, p, e, p2, e2])


def required_roll(closing_yaw_at_zero_roll: float, object_yaw: float) -> float:
    """Roll that turns the finger-closing axis across the bar (nearest to 0), from the closing
    axis' yaw at roll 0: the roll turns the closing axis by -roll about the vertical."""
    return -wrap_axis(object_yaw + math.pi / 2 - closing_yaw_at_zero_roll)


# --------------------------------------------------------------------- servo
class JointServo:
    """Integrating joint servo on the encoders: set-points in, pressure differences out.

    ``dp += (2 p_mean c1 r / c0) (q* - q)`` per step (the inverse of the muscles'
    unloaded equilibrium slope), starting from the last command so that it keeps
    what it learned about gravity's load.
    """

    def __init__(self, arm: SoftArm):
        if arm.driven_joints != DOF_NAMES:
            raise ConfigError("control.driven", "the grasp needs all five DoF driven (scenes/softarm_grasp.toml)")
        pairs = joint_muscles(arm.preset)
        k, qn, mean = [], [], []
        for n in DOF_NAMES:
            c0, c1 = pairs[n].muscle.linear_coefficients()
            p = arm.preset["joints"][n]["mean_pressure"]
            k.append(2.0 * p * c1 * pairs[n].sprocket_radius / c0)
            qn.append(pairs[n].neutral_angle)
            mean.append(p)
        self.arm = arm
        self.gain, self.neutral, self.mean = np.array(k), np.array(qn), np.array(mean)
        self.dp: np.ndarray | None = None

    def move(self, q_star: np.ndarray, n: int = 10, settle: float = 3.0, tolerance: float = 1e-3) -> np.ndarray:
        """Servo all five joints to ``q_star`` (``n`` corrections); returns the final encoder angles."""
        arm = self.arm
        q_star = np.asarray(q_star, np.float64)
        dp = (q_star - self.neutral) * self.gain if self.dp is None else \
            self.dp + self.gain * (q_star - arm.all_joint_angles())
        for _ in range(n):
            sent = arm.command(self.mean, dp)
            arm.settle(settle, tolerance)
            self.dp = sent[:, 0] - sent[:, 1]
            dp = self.dp + self.gain * (q_star - arm.all_joint_angles())
        return arm.all_joint_angles()

    def move_along(self, q_from: np.ndarray, q_to: np.ndarray, n_sub: int = 6, n_each: int = 2,
                   n_final: int = 10) -> np.ndarray:
        """Servo through ``n_sub`` set-points interpolated from ``q_from`` to ``q_to`` (joint space).

        A single jump lets the light wrist arrive long before the heavy shoulder, and the
        fingers swing sideways on the way; small steps keep the descent near the straight
        joint-space path (for the hand-down poses this is within 1 mm of vertical).
        """
        q_from, q_to = np.asarray(q_from, np.float64), np.asarray(q_to, np.float64)
        for s in np.linspace(0.0, 1.0, n_sub + 1)[1:-1]:
            self.move(q_from + s * (q_to - q_from), n=n_each, settle=1.5)
        return self.move(q_to, n=n_final)


# ---------------------------------------------------------------- controller
@dataclass
class GraspResult:
    """Ground-truth outcome of one grasp (evaluation)."""

    lift_m: float
    success: bool
    orientation_error_deg: float
    position_error_mm: float
    fingers_m: list = field(default_factory=list)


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
        y = self.map.predict(view.pixels, n_average)
        roll = float(np.clip(self.map.predict_aux(view.pixels, self.features(view), n_average), -1.8, 1.8))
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
        arm.data.qpos[arm._qpos_adr] = LOOK_POSE
        mujoco.mj_forward(arm.model, arm.data)
        return see_object(arm), y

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
        physically again (as :func:`run_grasp` does).
        """
        if not self.ready:
            raise RuntimeError("call initialize() before train_trial()")
        gen = PostureGenerator(arm) if gen is None else gen
        yaw, r, roll = self._babble_command(rng)
        v1, y1 = self._place_and_look(arm, gen, yaw, r, roll)
        d = rng.normal(0.0, 1.0, 3) * jitter
        v2, y2 = self._place_and_look(arm, gen, yaw + d[0], r + d[1], float(np.clip(roll + d[2], -1.8, 1.8)))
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
        servo.move_along(arm.all_joint_angles(), q_pre)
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
        self.map.set_state({k: (v if np.ndim(v) else v.item()) for k, v in state.items()})
        self.ready = True


def evaluate_kinematic(ctrl: GraspController, arm: SoftArm, poses: list[ObjectPose],
                       gen: PostureGenerator | None = None) -> dict[str, Any]:
    """Plan for each held-out pose (bar placed, seen from the look pose) and measure on the
    kinematic copy: grasp-centre distance to the bar (mm, horizontal) and orientation error
    (deg, finger-closing axis against the bar's cross axis)."""
    gen = PostureGenerator(arm) if gen is None else gen
    ori, pos = [], []
    for pose in poses:
        place_object(arm, pose)
        arm.data.qpos[arm._qpos_adr] = LOOK_POSE
        mujoco.mj_forward(arm.model, arm.data)
        view = see_object(arm)
        if not view.visible:
            ori.append(float("nan"))
            pos.append(float("nan"))
            continue
        _, q = ctrl.plan(view)
        centre, closing = gen.grasp_geometry(q)
        ori.append(abs(math.degrees(wrap_axis(closing - pose.yaw - math.pi / 2))))
        pos.append(1000.0 * float(np.hypot(centre[0] - pose.x, centre[1] - pose.y)))
    return {"orientation_error_deg": ori, "position_error_mm": pos,
            "mean_orientation_error_deg": float(np.nanmean(ori)), "mean_position_error_mm": float(np.nanmean(pos))}


def gripper_geometry(arm: SoftArm) -> tuple[np.ndarray, float]:
    """Ground truth of the simulated arm now: grasp centre (m) and finger-closing axis yaw (rad)."""
    b = arm.model.body("gripper").id
    R = arm.data.xmat[b].reshape(3, 3)
    return arm.data.xpos[b] + R[:, 2] * GRASP_OFFSET, wrap_axis(math.atan2(R[1, 0], R[0, 0]))


#: A grasp succeeds if the bar rises by this much (of the 6 cm lift) with the fingers stopped on it.
SUCCESS_LIFT = 0.03


def run_grasp(ctrl: GraspController, arm: SoftArm, pose: ObjectPose, seed: int = 0,
              frames: list | None = None) -> GraspResult:
    """One full-physics grasp of the bar at ``pose``: reset the arm (drift seed ``seed``), servo
    to the look pose, put the bar down, grasp; measure the outcome from the ground truth."""
    arm.reset(seed)
    servo = JointServo(arm)
    servo.move(LOOK_POSE)
    place_object(arm, pose)
    arm.step(0.5)
    _, z0 = object_pose(arm)
    at: dict[str, Any] = {}

    def observe(label: str) -> None:
        if label == "descended":
            centre, closing = gripper_geometry(arm)
            bar, _ = object_pose(arm)
            at["ori"] = abs(math.degrees(wrap_axis(closing - bar.yaw - math.pi / 2)))
            at["pos"] = 1000.0 * float(np.hypot(centre[0] - bar.x, centre[1] - bar.y))

    ctrl.grasp(arm, servo, frames, observe)
    _, z1 = object_pose(arm)
    fingers = arm.finger_positions()
    lift = float(z1 - z0)
    success = bool(lift >= SUCCESS_LIFT and np.all(fingers > SoftArm.GRIP_CLOSED + 0.005))
    return GraspResult(lift, success, at.get("ori", float("nan")), at.get("pos", float("nan")),
                       fingers.tolist())
