"""Kinematics of the SoftArm on a kinematic copy of its MuJoCo model: the grasp centre and the
robot's inverse kinematics, in one place.

**Forward.**  The grasp centre (between the finger pads) lies :data:`GRASP_OFFSET` along the
gripper body's z axis, ``c = x_g + R_g e_z GRASP_OFFSET``; the fingers close along the gripper
body's x axis ``R_g e_x``, whose yaw ``atan2(R_10, R_00)`` is an axis angle (modulo pi).
:func:`grasp_frame` computes both on any ``MjData`` (a kinematic copy, or the live arm for
ground truth).

**Inverse.**  :class:`ArmKinematics` holds one kinematic copy of the arm (its own ``MjData``,
so solving never moves the simulated arm) and solves the three problems the robot poses.
They share the copy, the forward model and the joint limits; their objectives differ
because the problems do:

* :meth:`ArmKinematics.reach_site` -- the gripper *site* at a 3-D point, orientation free, on
  the driven joints (3 equations; the 3-DoF preset drives 3 joints), by damped least squares
  ``dq = J^T (J J^T + lambda^2 I)^{-1} (p* - p(q))`` on MuJoCo's site Jacobian ``J``.  It is
  the model-based reaching baseline's IK (:mod:`cortexsim.robot.controllers.dls`), whose
  preset sets ``lambda`` and the number of iterations.
* :meth:`ArmKinematics.hand_down_pose` -- the grasp centre at a horizontal radius and height
  with the hand vertical (``wrist = pi - pitch - elbow``, :func:`hand_down`): 2 equations in
  (pitch, elbow) at yaw 0, exactly determined.  The learned grasp babbles on this manifold
  and measures its plans with it (:mod:`cortexsim.robot.controllers.grasp`).
* :meth:`ArmKinematics.horizontal_grasp_pose` -- the grasp centre at a 3-D point with the
  finger-closing axis horizontal (across a standing cylinder) and the gripper axis pulled
  towards horizontal, on all five joints: an over-determined weighted fit (the scripted
  grasp, :mod:`cortexsim.robot.scripted_grasp`).

The last two are bounded nonlinear least squares (SciPy's trust-region reflective method)
from a start clipped into the joint limits, :meth:`ArmKinematics.solve`.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import mujoco
import numpy as np
from scipy.optimize import OptimizeResult, least_squares

from cortexsim.errors import ConfigError

from .arm import SoftArm
from .scene import DOF_NAMES

#: Grasp centre (between the finger pads) along the gripper axis from the gripper body (m).
GRASP_OFFSET = 0.09


def wrap_axis(angle: float) -> float:
    """An axis angle folded into [-pi/2, pi/2)."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


def hand_down(yaw: float, pitch: float, elbow: float, roll: float) -> np.ndarray:
    """All five joint angles with the hand vertical: ``wrist = pi - pitch - elbow``.

    The pitch axes of shoulder, elbow and wrist are parallel, so the gripper axis points
    straight down when the three pitch angles sum to pi (a fixed posture synergy).
    """
    return np.array([yaw, pitch, elbow, math.pi - pitch - elbow, roll])


def grasp_frame(model: mujoco.MjModel, data: mujoco.MjData, gripper: int) -> tuple[np.ndarray, np.ndarray]:
    """Grasp centre (m) and the gripper body's rotation matrix ``R`` (3x3) in ``data``'s pose."""
    R = data.xmat[gripper].reshape(3, 3)
    return data.xpos[gripper] + R[:, 2] * GRASP_OFFSET, R


def closing_yaw(R: np.ndarray) -> float:
    """Yaw (rad, modulo pi) of the finger-closing axis ``R e_x``."""
    return wrap_axis(math.atan2(R[1, 0], R[0, 0]))


def gripper_id(model: mujoco.MjModel) -> int:
    """The id of the body ``gripper``; a :class:`ConfigError` if the scene has none."""
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "gripper")
    if b < 0:
        raise ConfigError("scene.mjcf", "the scene has no body named 'gripper'")
    return int(b)


class ArmKinematics:
    """A kinematic copy of ``arm`` over the joints ``dofs`` (default: all five DoFs).

    The copy starts from the arm's current pose (all of ``qpos``, the fingers included);
    the methods write only ``dofs``' angles into it.  ``ranges`` are their joint limits.
    """

    def __init__(self, arm: SoftArm, dofs: Sequence[str] | None = None):
        m = arm.model
        self.model = m
        self.data = mujoco.MjData(m)
        self.data.qpos[:] = arm.data.qpos
        self.dofs: tuple[str, ...] = tuple(DOF_NAMES if dofs is None else dofs)
        ids = [m.joint(n).id for n in self.dofs]
        self.qpos_adr = m.jnt_qposadr[ids]
        self.dof_adr = m.jnt_dofadr[ids]
        self.ranges = arm.joint_ranges(self.dofs)
        self._gripper: int | None = None

    @property
    def gripper(self) -> int:
        """The gripper body's id (looked up on first use: the reaching scenes need no gripper body)."""
        if self._gripper is None:
            self._gripper = gripper_id(self.model)
        return self._gripper

    # ----------------------------------------------------------------- forward
    def set(self, q: np.ndarray) -> None:
        """Put the copy's joints ``dofs`` at ``q`` and update its positions (``mj_kinematics``)."""
        self.data.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)

    def grasp_frame(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grasp centre (m) and gripper rotation at joint angles ``q`` (:func:`grasp_frame`)."""
        self.set(q)
        return grasp_frame(self.model, self.data, self.gripper)

    def grasp_geometry(self, q: np.ndarray) -> tuple[np.ndarray, float]:
        """Grasp centre (m) and the finger-closing axis' yaw (rad, modulo pi) at joint angles ``q``."""
        centre, R = self.grasp_frame(q)
        return centre, closing_yaw(R)

    # ----------------------------------------------------------------- inverse
    @staticmethod
    def solve(residual: Callable[[np.ndarray], Sequence[float]], x0: Sequence[float], lo: np.ndarray,
              hi: np.ndarray, **options: float) -> OptimizeResult:
        """Bounded nonlinear least squares ``min |residual(x)|^2``, ``lo <= x <= hi``, from ``x0``
        clipped into the bounds (SciPy's trust-region reflective method; ``options``: its
        ``xtol``, ``ftol``, ...)."""
        return least_squares(residual, np.clip(x0, lo, hi), bounds=(lo, hi), **options)

    def reach_site(self, target: np.ndarray, damping: float, iterations: int, site: str = "gripper_site",
                   tolerance: float = 1e-5) -> np.ndarray:
        """Joint angles (``dofs``) putting ``site`` at ``target`` by damped least squares.

        Iterates ``dq = J^T (J J^T + damping^2 I)^{-1} (target - p(q))`` (``J``: the site's
        positional Jacobian over ``dofs``), each step clipped to the joint limits, until the
        error is below ``tolerance`` (m) or after ``iterations`` steps.  The damping keeps
        the step finite near singular poses, where the arm cannot move the site along
        some direction.
        """
        m, d = self.model, self.data
        site_id = m.site(site).id
        adr, lo, hi = self.qpos_adr, self.ranges[:, 0], self.ranges[:, 1]
        jacp = np.zeros((3, m.nv))
        lam2 = damping ** 2
        for _ in range(iterations):
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            err = np.asarray(target) - d.site_xpos[site_id]
            if np.linalg.norm(err) < tolerance:
                break
            mujoco.mj_jacSite(m, d, jacp, None, site_id)
            J = jacp[:, self.dof_adr]
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(3), err)
            d.qpos[adr] = np.clip(d.qpos[adr] + dq, lo, hi)
        return d.qpos[adr].copy()

    def _require_all_dofs(self, what: str) -> None:
        if self.dofs != DOF_NAMES:
            raise ConfigError("control.driven", f"{what} needs the copy over all five DoFs {DOF_NAMES}")

    def hand_down_pose(self, radius: float, height: float, start: tuple[float, float] = (1.3, 1.4)
                       ) -> tuple[float, float, float]:
        """(pitch, elbow, residual m) putting the hand-down grasp centre at (radius, height).

        At yaw 0 the grasp centre's x is the horizontal radius; the residual is
        ``(c_x - radius, c_z - height)`` over (shoulder pitch, elbow) within their limits,
        the wrist following from :func:`hand_down`.  ``start``: the initial (pitch, elbow).
        """
        self._require_all_dofs("the hand-down pose")
        lo, hi = self.ranges[1:3, 0], self.ranges[1:3, 1]

        def res(p: np.ndarray) -> list[float]:
            c, _ = self.grasp_frame(hand_down(0.0, p[0], p[1], 0.0))
            return [c[0] - radius, c[2] - height]

        s = self.solve(res, start, lo, hi, xtol=1e-10, ftol=1e-10)
        return float(s.x[0]), float(s.x[1]), float(np.max(np.abs(res(s.x))))

    def horizontal_grasp_pose(self, centre: np.ndarray, q0: np.ndarray) -> tuple[np.ndarray, float]:
        """All five joint angles placing the grasp centre at ``centre`` with the finger-closing
        axis horizontal; returns (q, distance of the grasp centre from ``centre`` in m).

        Residuals: the position error weighted 10 (it must win), the closing axis' vertical
        component ``R_20`` (the roll that keeps both fingers at one height), and
        ``0.3 R_22``, a weak pull of the gripper axis towards horizontal (an approach from
        the side, not from above), from ``q0`` (SciPy's default tolerances).
        """
        self._require_all_dofs("the horizontal grasp pose")

        def res(q: np.ndarray) -> np.ndarray:
            P, R = self.grasp_frame(q)
            return np.r_[(P - centre) * 10.0, R[2, 0], 0.3 * R[2, 2]]

        s = self.solve(res, q0, self.ranges[:, 0], self.ranges[:, 1])
        P, _ = self.grasp_frame(s.x)
        return s.x, float(np.linalg.norm(P - centre))
