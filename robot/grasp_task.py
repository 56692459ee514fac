"""The grasp task (Sarkar & Schulten 1995): a bar on the table, what the cameras show of it,
one trial and its ground-truth outcome.

The world is ``scenes/softarm_grasp.toml``: a blue bar 4 x 4 x 12 cm lying on the table
(free joint ``bar_free``).  A held-out or training pose is drawn by
:func:`sample_object_pose`: grasp radius, azimuth and the bar's yaw relative to the tangent
of the azimuth circle, so that the roll that turns the fingers across it stays within the
roll's range without a branch cut.

What a controller is given: camera frames (:func:`see_object`: the blob's centroid and
principal axis in both cameras), the encoders, the finger encoders.  Ground truth
(:func:`object_pose`, :func:`gripper_geometry`) serves the trial's set-up and its
evaluation only: :func:`run_grasp` (full physics) and :func:`evaluate_kinematic` (the plan,
measured on a kinematic copy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import mujoco
import numpy as np

from cortexsim.errors import ConfigError

from .arm import SoftArm
from .kinematics import ArmKinematics, closing_yaw, grasp_frame, gripper_id, wrap_axis
from .servo import JointServo
from .vision import BLUE, ColourThreshold, jpeg_round_trip, locate_object

#: Arm raised and drawn back: the cameras see the whole table (shoulder yaw, pitch, elbow, wrist, roll).
LOOK_POSE = np.array([0.0, -0.3, 0.4, 0.5, 0.0])
BAR_HALF_HEIGHT = 0.02      # the bar lies on the table: centre at z = 0.02
GRASP_HEIGHT = 0.03         # finger centres this high above the table when grasping
PRE_GRASP_RISE = 0.06       # the pre-grasp (and lift) pose is this much higher
#: Held-out and training objects: grasp radius (m), azimuth (rad) and yaw relative to the
#: tangent of the azimuth circle (rad): the roll stays within its range without a branch cut.
OBJECT_REGION = {"radius": (0.30, 0.50), "azimuth": (-0.45, 0.45), "yaw": (-0.9, 0.9)}
#: A grasp succeeds if the bar rises by this much (of the 6 cm lift) with the fingers stopped on it.
SUCCESS_LIFT = 0.03


@dataclass(frozen=True)
class ObjectPose:
    """Ground truth of the bar lying on the table: centre (x, y) in m and yaw of its long axis (rad)."""

    x: float
    y: float
    yaw: float


def orientation_features(angles: np.ndarray) -> np.ndarray:
    """``(cos 2a, sin 2a)`` per camera: an axis angle ``a`` (modulo pi) without a discontinuity."""
    a = 2.0 * np.asarray(angles, np.float64)
    return np.stack([np.cos(a), np.sin(a)], axis=-1).reshape(-1)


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


# --------------------------------------------------------------------- the world
def _bar_joint(arm: SoftArm) -> tuple[int, int]:
    """(qpos address, dof address) of the bar's free joint."""
    j = mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_JOINT, "bar_free")
    if j < 0:
        raise ConfigError("scene.mjcf", "the scene has no bar (use scenes/softarm_grasp.toml)")
    return int(arm.model.jnt_qposadr[j]), int(arm.model.jnt_dofadr[j])


def place_object(arm: SoftArm, pose: ObjectPose) -> None:
    """Put the bar at rest on the table at ``pose`` (the experimenter's hand, not the controller's)."""
    a, dof = _bar_joint(arm)
    d = arm.data
    d.qpos[a:a + 3] = [pose.x, pose.y, BAR_HALF_HEIGHT]
    d.qpos[a + 3:a + 7] = [math.cos(pose.yaw / 2), 0.0, 0.0, math.sin(pose.yaw / 2)]
    d.qvel[dof:dof + 6] = 0.0
    mujoco.mj_forward(arm.model, d)


def object_pose(arm: SoftArm) -> tuple[ObjectPose, float]:
    """Ground truth: the bar's pose and its centre's height (m); for evaluation only."""
    a, _ = _bar_joint(arm)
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


def view_from_look_pose(arm: SoftArm) -> ObjectView:
    """Set the arm to :data:`LOOK_POSE` kinematically (no dynamics) and look (:func:`see_object`)."""
    arm.set_joint_angles(LOOK_POSE)
    return see_object(arm)


def gripper_geometry(arm: SoftArm) -> tuple[np.ndarray, float]:
    """Ground truth of the simulated arm now: grasp centre (m) and finger-closing axis yaw (rad)."""
    centre, R = grasp_frame(arm.model, arm.data, gripper_id(arm.model))
    return centre, closing_yaw(R)


def required_roll(closing_yaw_at_zero_roll: float, object_yaw: float) -> float:
    """Roll that turns the finger-closing axis across the bar (nearest to 0), from the closing
    axis' yaw at roll 0: the roll turns the closing axis by -roll about the vertical."""
    return -wrap_axis(object_yaw + math.pi / 2 - closing_yaw_at_zero_roll)


def orientation_error_deg(closing: float, object_yaw: float) -> float:
    """Angle (deg) between the finger-closing axis and the bar's cross axis (modulo 180)."""
    return abs(math.degrees(wrap_axis(closing - object_yaw - math.pi / 2)))


def position_error_mm(centre: np.ndarray, pose: ObjectPose) -> float:
    """Horizontal distance (mm) of the grasp centre from the bar's centre."""
    return 1000.0 * float(np.hypot(centre[0] - pose.x, centre[1] - pose.y))


# ------------------------------------------------------------------ the trial
class GraspPlanner(Protocol):
    """What the trials need of a grasp controller (:class:`cortexsim.robot.controllers.grasp.GraspController`)."""

    def plan(self, view: ObjectView) -> tuple[np.ndarray, np.ndarray]:
        """(pre-grasp, grasp) joint set-points for a seen object."""

    def grasp(self, arm: SoftArm, servo: JointServo, frames: list | None = None,
              observer: Callable[[str], None] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Grasp the object in view, calling ``observer`` with each stage's label."""


@dataclass
class GraspResult:
    """Ground-truth outcome of one grasp (evaluation)."""

    lift_m: float
    success: bool
    orientation_error_deg: float
    position_error_mm: float
    fingers_m: list = field(default_factory=list)


def grasp_succeeded(lift_m: float, fingers_m: np.ndarray) -> bool:
    """Success: the bar rose by :data:`SUCCESS_LIFT` and both fingers stopped on it (5 mm short
    of closing fully), i.e. it is held, not pushed."""
    return bool(lift_m >= SUCCESS_LIFT and np.all(fingers_m > SoftArm.GRIP_CLOSED + 0.005))


def run_grasp(ctrl: GraspPlanner, arm: SoftArm, pose: ObjectPose, seed: int = 0,
              frames: list | None = None) -> GraspResult:
    """One full-physics grasp of the bar at ``pose``: reset the arm (drift seed ``seed``), servo
    to the look pose, put the bar down, grasp; measure the outcome from the ground truth
    (errors when the fingers have descended, lift after the lift)."""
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
            at["ori"] = orientation_error_deg(closing, bar.yaw)
            at["pos"] = position_error_mm(centre, bar)

    ctrl.grasp(arm, servo, frames, observe)
    _, z1 = object_pose(arm)
    fingers = arm.finger_positions()
    lift = float(z1 - z0)
    return GraspResult(lift, grasp_succeeded(lift, fingers), at.get("ori", float("nan")),
                       at.get("pos", float("nan")), fingers.tolist())


def evaluate_kinematic(ctrl: GraspPlanner, arm: SoftArm, poses: list[ObjectPose],
                       kinematics: ArmKinematics | None = None) -> dict[str, Any]:
    """Plan for each held-out pose (bar placed, seen from the look pose) and measure the plan on
    the kinematic copy: grasp-centre distance to the bar (mm, horizontal) and orientation
    error (deg, finger-closing axis against the bar's cross axis); NaN where unseen."""
    kin = ArmKinematics(arm) if kinematics is None else kinematics
    ori, pos = [], []
    for pose in poses:
        place_object(arm, pose)
        view = view_from_look_pose(arm)
        if not view.visible:
            ori.append(float("nan"))
            pos.append(float("nan"))
            continue
        _, q = ctrl.plan(view)
        centre, closing = kin.grasp_geometry(q)
        ori.append(orientation_error_deg(closing, pose.yaw))
        pos.append(position_error_mm(centre, pose))
    return {"orientation_error_deg": ori, "position_error_mm": pos,
            "mean_orientation_error_deg": float(np.nanmean(ori)), "mean_position_error_mm": float(np.nanmean(pos))}
