"""Tracking a moving target (Schulten & Zeller: "tracking of moving targets" is what comes next).

**Paths.**  A target point moves at a constant speed along a closed smooth curve through the
workspace, in a plane through a centre ``c`` spanned by the orthonormal ``e1, e2``:

    circle:        x(phi) = c + r (cos phi e1 + sin phi e2),
    figure-eight:  x(phi) = c + r (sin phi e1 + sin phi cos phi e2)   (Gerono's lemniscate),

re-parametrised by arc length ``s`` (a fine table of ``phi`` against ``s``), so that the
target at time ``t`` is ``x(phi(v t mod L))`` for the speed ``v`` and the path's length ``L``.
:func:`workspace_path` places it where the arm can follow and both cameras see it open:
``c`` is where the nominal arm (no drift, hysteresis or creep) settles under
:data:`CENTRE_COMMAND`, and the plane's normal is :data:`PLANE_NORMAL` in the arm's frame
there (radial, tangential, up); ``e1`` is the plane's horizontal direction, ``e2 = n x e1``.
The controllers see the target, as every target, as its projection into the two cameras
(:func:`cortexsim.robot.cameras.project_points`); :func:`check_path` verifies that every point
of the path is reachable and in both images, and that neither camera sees the plane edge-on.

**Control.**  The controller sees one camera frame per control period ``T`` (10 Hz of
simulated time by default) and sends one command per frame; the arm does not settle in
between.  At frame ``k`` the target is seen at ``u_k`` and the gripper at ``v_k``.  The
target one period ahead is predicted from the last two observations (constant velocity),

    u^_{k+1} = u_k + h (u_k - u_{k-1})      (h = 1 period; h = 0: no prediction).

The TRN controller (Schulten & Zeller eqs. [2]-[3]) sends the map's coarse move to the
predicted target plus a correction ``c_k`` that integrates eq. [3]'s Jacobian steps,

    theta_k = theta_s + A_s (u^_{k+1} - w_s) + c_k,   c_k = c_{k-1} + g A_s (u_k - v_k),

(``s`` the unit nearest the target; for a target at rest this is eq. [3]'s iteration
``theta_n = theta_{n-1} + g A_s (u - v_{n-1})``).  ``c_0`` is what the ordinary reach to the
path's start point converged to.  The model-based baseline (:mod:`.controllers.dls`) does the
same in joint space with the ground-truth target and its own inverse kinematics ``q*(x)``
and servo law (:class:`cortexsim.robot.servo.ServoLaw`: gain ``K``, neutral angles ``q_n``):

    theta_k = K (q*(x^_{k+1}) - q_n) + c_k,   c_k = c_{k-1} + g K (q*(x_k) - q_k).

Commands are clipped to the preset's command box, and the correction with them (no wind-up).
The tracking error at frame ``k`` is ``|v_k - u_k|`` (mean over the two cameras, px) and the
ground-truth distance of the marker from the target (mm); the first ``warmup_s`` seconds
(the start from rest) are left out of the statistics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable

import numpy as np

from cortexsim.errors import ConfigError

from .controllers.plant import ArmPlant, Observation, pixel_error
from .kinematics import ArmKinematics
from .targets import BORDER_MARGIN_PX, TargetGenerator

PATH_KINDS = ("circle", "figure_eight")
#: Pressure differences (bar: shoulder yaw, elbow, wrist) whose settled gripper position is the
#: paths' centre, and the paths' plane normal (radial, tangential, up).  Found by a scan over
#: centres and normals with :func:`check_path`'s inverse kinematics: the planes that a circle
#: of 8 cm fits in about the middle of the pressure box contain the tangential direction,
#: which the first camera looks along (the path a line in its image); this centre and normal
#: fit it with ``|n . d| = 0.45`` for both cameras' viewing directions ``d`` (the circle's image
#: an ellipse of axis ratio 0.45).  A first candidate, (0, -0.5, 1.5) / (-0.75, 0.43, 0.5),
#: crossed a region where the TRN's correction misleads on the hysteretic arm: holding a
#: target there, the integrated correction of :class:`TRNTracker` drifted from 4.6 to 11 px
#: (0.1 px on the arm without hysteresis, drift and creep); on this one it holds 0.1-0.3 px.
CENTRE_COMMAND = (0.0, -1.0, 2.0)
PLANE_NORMAL = (-0.61, 0.35, 0.71)
MIN_OPENNESS = 0.2       # |n . d| below this: a camera sees the path nearly edge-on
RADIUS_M = 0.08
PERIOD_S = 0.1
_TABLE = 4096      # points of the arc-length table


@dataclass(frozen=True)
class TargetPath:
    """A closed smooth path (``kind`` in :data:`PATH_KINDS`) of size ``radius`` (m) about
    ``centre`` in the plane of the rows of ``axes`` (2, 3); positions by arc length."""

    kind: str
    centre: np.ndarray
    axes: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        if self.kind not in PATH_KINDS:
            raise ConfigError("tracking.path", f"must be one of {', '.join(PATH_KINDS)}, got {self.kind!r}")
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ConfigError("tracking.radius", f"must be a finite length > 0 (m), got {self.radius!r}")
        axes = np.asarray(self.axes, np.float64)
        if axes.shape != (2, 3) or not np.allclose(axes @ axes.T, np.eye(2), atol=1e-9):
            raise ConfigError("tracking.axes", "must be two orthonormal 3-D vectors")

    def shape(self, phi: np.ndarray) -> np.ndarray:
        """``x(phi)`` (..., 3) of the module docstring's equations."""
        phi = np.asarray(phi, np.float64)[..., None]
        if self.kind == "circle":
            a, b = np.cos(phi), np.sin(phi)
        else:
            a, b = np.sin(phi), np.sin(phi) * np.cos(phi)
        return np.asarray(self.centre) + self.radius * (a * self.axes[0] + b * self.axes[1])

    @cached_property
    def _arc(self) -> tuple[np.ndarray, np.ndarray]:
        phi = np.linspace(0.0, 2.0 * np.pi, _TABLE + 1)
        steps = np.linalg.norm(np.diff(self.shape(phi), axis=0), axis=1)
        return phi, np.concatenate([[0.0], np.cumsum(steps)])

    @property
    def length(self) -> float:
        """The path's length ``L`` (m)."""
        return float(self._arc[1][-1])

    def position(self, s: np.ndarray | float) -> np.ndarray:
        """The point at arc length ``s`` (m) from the start, periodic in ``L``."""
        phi, arc = self._arc
        return self.shape(np.interp(np.mod(s, self.length), arc, phi))

    def at_time(self, t: np.ndarray | float, speed: float) -> np.ndarray:
        """The target at time ``t`` (s) moving at ``speed`` (m/s)."""
        return self.position(np.asarray(t, np.float64) * speed)


def workspace_path(kind: str, generator: TargetGenerator, radius: float = RADIUS_M,
                   centre_command: tuple[float, ...] = CENTRE_COMMAND,
                   normal: tuple[float, float, float] = PLANE_NORMAL) -> TargetPath:
    """The ``kind`` path of the module docstring, placed on ``generator``'s nominal arm."""
    arm = generator.arm
    if len(centre_command) != len(arm.driven_joints):
        raise ConfigError("tracking.centre_command", f"needs one pressure per driven DoF "
                                                     f"({len(arm.driven_joints)}), got {list(centre_command)}")
    arm.reset(0)
    command = np.asarray(centre_command, np.float64)
    arm.command(None if arm.fixed_compliance else np.full(len(command), np.mean(arm.pressure_range)), command)
    arm.settle(max_time=3.0, tolerance=1e-4)
    centre = arm.gripper_position()
    radial = np.array([centre[0], centre[1], 0.0])
    radial /= np.linalg.norm(radial)
    up = np.array([0.0, 0.0, 1.0])
    n = np.asarray(normal, np.float64) @ np.stack([radial, np.cross(up, radial), up])
    norm = float(np.linalg.norm(n))
    # A vertical normal leaves the plane's horizontal direction e1 undefined.
    if not (np.all(np.isfinite(n)) and norm > 0) or abs(n[2]) > norm * (1.0 - 1e-9):
        raise ConfigError("tracking.normal", f"must be a finite direction, not vertical, got {list(normal)}")
    n /= norm
    e1 = np.cross(n, up)
    e1 /= np.linalg.norm(e1)
    return TargetPath(kind, centre, np.stack([e1, np.cross(n, e1)]), float(radius))


def check_path(path: TargetPath, generator: TargetGenerator, damping: float = 0.02, iterations: int = 300,
               n_points: int = 64, tolerance_m: float = 1e-3) -> dict[str, float]:
    """Refuse (ConfigError) a path the arm cannot follow: every one of ``n_points`` points must be
    reached by the nominal arm's inverse kinematics within ``tolerance_m`` inside the joint
    limits, and be seen by both cameras ``BORDER_MARGIN_PX`` inside the image, neither seeing the
    plane edge-on (``|n . d| >= MIN_OPENNESS``, ``d`` the unit direction from the camera to the centre).

    Returns the worst IK residual (m), the smallest distance to an image border (px) and the
    smallest ``|n . d|``.
    """
    from .cameras import camera_frame

    arm = generator.arm
    n = np.cross(path.axes[0], path.axes[1])
    openness = min(abs(float(n @ (path.centre - p) / np.linalg.norm(path.centre - p)))
                   for p in (camera_frame(arm.model, arm.data, i)[0] for i in generator.cam_ids))
    kin = ArmKinematics(arm, arm.driven_joints)
    site = arm.model.site("gripper_site").id
    worst, margin = 0.0, float("inf")
    for x in path.position(np.linspace(0.0, path.length, n_points, endpoint=False)):
        kin.set(kin.reach_site(x, damping, iterations))
        worst = max(worst, float(np.linalg.norm(kin.data.site_xpos[site] - x)))
        px = generator.project(x)
        u, v = px[0::2], px[1::2]
        margin = min(margin, float(np.min(np.concatenate([u, v, generator.width - u, generator.height - v]))))
    if not worst <= tolerance_m:
        raise ConfigError("tracking.radius", f"the {path.kind} of radius {path.radius} m leaves the arm's reach "
                                             f"(inverse kinematics misses by {worst * 1000:.1f} mm): make it smaller")
    if not margin >= BORDER_MARGIN_PX:
        raise ConfigError("tracking.radius", f"the {path.kind} of radius {path.radius} m leaves a camera's "
                                             f"view ({margin:.1f} px from a border)")
    if not openness >= MIN_OPENNESS:
        raise ConfigError("tracking.normal", f"a camera sees the path's plane edge-on (|n . d| = {openness:.2f} "
                                             f"< {MIN_OPENNESS}): tilt it")
    return {"ik_residual_m": worst, "border_margin_px": margin, "view_openness": openness}


def predict_ahead(previous: np.ndarray | None, current: np.ndarray, horizon: float) -> np.ndarray:
    """Constant-velocity prediction ``x_k + h (x_k - x_{k-1})`` (``current`` alone without a previous)."""
    current = np.asarray(current, np.float64)
    if previous is None or horizon == 0:
        return current.copy()
    return current + horizon * (current - np.asarray(previous, np.float64))


@dataclass(frozen=True)
class TargetView:
    """The target at one frame: seen (pixels) and predicted one period ahead; ground truth (m)
    now and predicted, for the model-based baseline only."""

    px: np.ndarray
    px_ahead: np.ndarray
    position: np.ndarray
    position_ahead: np.ndarray


class TRNTracker:
    """Tracking with a trained :class:`~cortexsim.robot.controllers.trn.TRNController`: the coarse
    move to the predicted target plus the integrated Jacobian correction (module docstring).

    ``gain``: g; ``n_average``: the coarse move and ``A_s`` averaged over this many units nearest
    the target (default: the controller's); ``jacobian_at="gripper"`` takes ``A_s`` of the units
    nearest the gripper's pixels instead (measured no better on the figure's paths).
    """

    def __init__(self, controller, gain: float = 0.5, n_average: int | None = None, jacobian_at: str = "target"):
        self.controller, self.gain = controller, float(gain)
        self.k = controller.n_average if n_average is None else n_average
        self.jacobian_at = jacobian_at
        self.correction: np.ndarray | None = None
        self.clip: Callable[[np.ndarray], np.ndarray] = np.asarray

    def coarse(self, u: np.ndarray) -> np.ndarray:
        """``theta_s + A_s (u - w_s)`` (+ the controller's shared offset)."""
        c = self.controller
        return c.map.predict(np.asarray(u, np.float64)[None, :], self.k)[0] + c.bias

    def start(self, plant: ArmPlant, view: TargetView) -> None:
        """Reach the start point (the controller's own reach) and keep its converged correction."""
        reach = self.controller.reach(plant, view.px)
        self.clip = plant.clip
        last = reach.commands[-1] if reach.commands else self.coarse(view.px)
        self.correction = np.asarray(last, np.float64) - self.coarse(view.px)

    def command(self, view: TargetView, obs: Observation) -> np.ndarray:
        """The command for this frame."""
        if obs.visible:
            at = view.px if self.jacobian_at == "target" else obs.pixels
            jac = self.controller.map.local_jacobian(at, self.k)
            self.correction = self.correction + self.gain * (jac @ (view.px - obs.pixels))
        coarse = self.coarse(view.px_ahead)
        theta = self.clip(coarse + self.correction)
        self.correction = theta - coarse
        return theta


class DLSTracker:
    """Tracking with the model-based baseline (:class:`~cortexsim.robot.controllers.dls.DLSController`):
    IK of the predicted ground-truth target, the servo's open-loop command, the integrated
    encoder correction (module docstring)."""

    def __init__(self, controller, gain: float = 0.5):
        self.controller, self.gain = controller, float(gain)
        self.correction: np.ndarray | None = None
        self.kin: ArmKinematics | None = None
        self.clip: Callable[[np.ndarray], np.ndarray] = np.asarray

    def ik(self, x: np.ndarray) -> np.ndarray:
        c = self.controller.settings["controller"]
        return self.kin.reach_site(x, c["damping"], c["ik_iterations"])

    def start(self, plant: ArmPlant, view: TargetView) -> None:
        reach = self.controller.reach(plant, view.px, view.position)
        self.clip = plant.clip
        # One kinematic copy for the whole run: each solve starts from the last (warm start).
        self.kin = ArmKinematics(plant.arm, plant.arm.driven_joints)
        first = self.controller.servo.first_command(self.ik(view.position))
        self.correction = np.asarray(reach.commands[-1] if reach.commands else first, np.float64) - first

    def command(self, view: TargetView, obs: Observation) -> np.ndarray:
        servo = self.controller.servo
        self.correction = self.correction + self.gain * servo.gain * (self.ik(view.position) - obs.joints)
        first = servo.first_command(self.ik(view.position_ahead))
        theta = self.clip(first + self.correction)
        self.correction = theta - first
        return theta


@dataclass
class TrackingRun:
    """Per frame: time (s), target and gripper pixels, errors (px; mm ground truth)."""

    path: str
    speed_mm_s: float
    horizon: float
    period: float
    warmup_frames: int
    time: list[float] = field(default_factory=list)
    target_px: list[np.ndarray] = field(default_factory=list)
    gripper_px: list[np.ndarray] = field(default_factory=list)
    error_px: list[float] = field(default_factory=list)
    error_mm: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Mean and 90th percentile of the errors after the warm-up (px over frames where both
        cameras saw the gripper), and how many frames lost it."""
        px = np.asarray(self.error_px[self.warmup_frames:], np.float64)
        mm = np.asarray(self.error_mm[self.warmup_frames:], np.float64)
        seen = px[np.isfinite(px)]
        nan = float("nan")
        return {"path": self.path, "speed": self.speed_mm_s, "horizon": self.horizon,
                "mean_px": float(np.mean(seen)) if seen.size else nan,
                "p90_px": float(np.percentile(seen, 90)) if seen.size else nan,
                "mean_mm": float(np.mean(mm)) if mm.size else nan,
                "p90_mm": float(np.percentile(mm, 90)) if mm.size else nan,
                "n_frames": int(px.size), "n_unseen": int(px.size - seen.size)}


def send(plant: ArmPlant, pressures: np.ndarray, period: float) -> np.ndarray:
    """Send a (clipped) command and let ``period`` simulated seconds pass, without settling."""
    sent = plant.clip(pressures)
    arm = plant.arm
    arm.command(None if arm.fixed_compliance else np.full(len(sent), np.mean(arm.pressure_range)), sent)
    arm.step(period)
    return sent


def track(plant: ArmPlant, tracker, path: TargetPath, speed_mm_s: float, project: Callable[[np.ndarray], np.ndarray],
          period: float = PERIOD_S, laps: float = 1.0, horizon: float = 1.0, warmup_s: float = 1.0,
          actuate: Callable[[Any, np.ndarray, float], np.ndarray] = send) -> TrackingRun:
    """Follow ``path`` at ``speed_mm_s`` for ``laps`` laps, one frame and one command per ``period``.

    ``tracker``: :class:`TRNTracker` or :class:`DLSTracker`; ``project``: world point -> the
    target's pixels (u1, v1, u2, v2); ``horizon``: the prediction in periods (0: none);
    ``actuate(plant, command, period)``: how a command reaches the arm (:func:`send`).
    """
    if not (math.isfinite(speed_mm_s) and speed_mm_s > 0):
        raise ConfigError("tracking.speed", f"must be a finite speed > 0 (mm/s), got {speed_mm_s!r}")
    if not (math.isfinite(period) and period > 0):
        raise ConfigError("tracking.period", f"must be > 0 (s), got {period!r}")
    if not (math.isfinite(horizon) and horizon >= 0):
        raise ConfigError("tracking.horizon", f"must be >= 0 (periods), got {horizon!r}")
    speed = speed_mm_s / 1000.0
    n_frames = max(1, int(round(laps * path.length / speed / period)))
    run = TrackingRun(path.kind, float(speed_mm_s), float(horizon), float(period),
                      min(int(round(warmup_s / period)), n_frames - 1))
    x = path.at_time(0.0, speed)
    u = project(x)
    tracker.start(plant, TargetView(u, u, x, x))
    prev_x = prev_u = None
    for k in range(n_frames):
        t = k * period
        x = path.at_time(t, speed)
        u = project(x)
        obs = plant.observe()
        run.time.append(t)
        run.target_px.append(u)
        run.gripper_px.append(obs.pixels)
        run.error_px.append(pixel_error(obs.pixels, u) if obs.visible else float("nan"))
        run.error_mm.append(float(np.linalg.norm(plant.true_position() - x) * 1000.0))
        view = TargetView(u, predict_ahead(prev_u, u, horizon), x, predict_ahead(prev_x, x, horizon))
        actuate(plant, tracker.command(view, obs), period)
        prev_x, prev_u = x, u
    return run
