"""Tracking a moving target (cortexsim.robot.tracking): the paths, the prediction, the loop."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.robot import tracking as T
from cortexsim.robot.controllers.plant import Observation, pixel_error

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_tracking')

AXES = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
CENTRE = np.array([0.5, 0.0, 0.4])


@pytest.mark.parametrize("kind", T.PATH_KINDS)
def test_path_is_smooth_periodic_and_at_constant_speed(kind):
    path = T.TargetPath(kind, CENTRE, AXES, 0.08)
    s = np.linspace(0.0, path.length, 2001)
    x = path.position(s)
    # Periodic: one length further is the same point, and the path closes on itself.
    assert np.allclose(path.position(s + path.length), x, atol=1e-9)
    assert np.allclose(x[0], x[-1], atol=1e-9)
    # Arc-length parametrisation: equal steps of s are equal steps along the path (speed constant).
    step = np.linalg.norm(np.diff(x, axis=0), axis=1)
    assert np.allclose(step, path.length / 2000, rtol=2e-3)
    # Smooth: the direction turns by little per step (no corner), and the path stays in its plane.
    d = np.diff(x, axis=0) / step[:, None]
    turn = np.degrees(np.arccos(np.clip(np.sum(d[1:] * d[:-1], axis=1), -1, 1)))
    assert turn.max() < 1.0
    normal = np.cross(AXES[0], AXES[1])
    assert np.allclose((x - CENTRE) @ normal, 0.0, atol=1e-12)
    # Time: speed v for t seconds is arc length v t.
    assert np.allclose(path.at_time(2.0, 0.03), path.position(0.06))


def test_circle_and_figure_eight_known_geometry():
    r = 0.08
    circle = T.TargetPath("circle", CENTRE, AXES, r)
    assert circle.length == pytest.approx(2 * np.pi * r, rel=1e-6)
    x = circle.position(np.linspace(0, circle.length, 500))
    assert np.allclose(np.linalg.norm(x - CENTRE, axis=1), r)
    eight = T.TargetPath("figure_eight", CENTRE, AXES, r)
    y = eight.position(np.linspace(0, eight.length, 4001)) - CENTRE
    a, b = y @ AXES[0], y @ AXES[1]
    # Gerono's lemniscate: +-r along e1, +-r/2 along e2, through the centre twice (phi = 0, pi).
    assert a.max() == pytest.approx(r, rel=1e-4) and a.min() == pytest.approx(-r, rel=1e-4)
    assert b.max() == pytest.approx(r / 2, rel=1e-3)
    assert np.allclose(eight.shape(np.array([0.0, np.pi])), CENTRE, atol=1e-12)


def test_bad_paths_are_refused():
    with pytest.raises(ConfigError, match="tracking.path"):
        T.TargetPath("square", CENTRE, AXES, 0.1)
    with pytest.raises(ConfigError, match="tracking.radius"):
        T.TargetPath("circle", CENTRE, AXES, -1.0)
    with pytest.raises(ConfigError, match="tracking.axes"):
        T.TargetPath("circle", CENTRE, np.array([[1.0, 0, 0], [1.0, 0, 0]]), 0.1)


@pytest.fixture(scope="module")
def generator():
    from cortexsim.robot.controllers import load_settings, make_targets
    gen = make_targets(load_settings("robot_trn"))
    yield gen
    gen.close()


@pytest.mark.parametrize("kind", T.PATH_KINDS)
def test_workspace_paths_are_reachable_and_seen_by_both_cameras(generator, kind):
    path = T.workspace_path(kind, generator)
    check = T.check_path(path, generator)
    assert check["ik_residual_m"] < 1e-3 and check["border_margin_px"] >= 12 and check["view_openness"] >= 0.2
    # Independently of check_path: every point projects inside both images.
    px = np.array([generator.project(x) for x in path.position(np.linspace(0, path.length, 50))])
    assert np.all(px[:, 0::2] > 0) and np.all(px[:, 0::2] < generator.width)
    assert np.all(px[:, 1::2] > 0) and np.all(px[:, 1::2] < generator.height)
    # Both cameras see the path open, not as a line: its image spans > 10 px both ways.
    assert np.all(np.ptp(px, axis=0) > 10)


def test_a_path_out_of_reach_is_refused(generator):
    with pytest.raises(ConfigError, match="tracking.radius"):
        T.check_path(T.workspace_path("circle", generator, radius=0.4), generator, n_points=16)


def test_constant_velocity_prediction():
    assert np.allclose(T.predict_ahead(np.array([1.0, 2.0]), np.array([2.0, 4.0]), 1.0), [3.0, 6.0])
    assert np.allclose(T.predict_ahead(None, np.array([2.0, 4.0]), 1.0), [2.0, 4.0])
    assert np.allclose(T.predict_ahead(np.array([1.0, 2.0]), np.array([2.0, 4.0]), 0.0), [2.0, 4.0])


# --------------------------------------------------------- the loop on a known plant
M = np.array([[40.0, 5.0, 0.0], [0.0, 30.0, 8.0], [35.0, 0.0, 6.0], [3.0, 25.0, 20.0]])   # px per bar
B = np.array([160.0, 120.0, 170.0, 110.0])


class LinearPlant:
    """Pixels ``v = M theta + b``; the arm reaches a fraction ``1 - exp(-T/tau)`` of each command
    per period (tau = 0: at once).  Positions are the pressures (the mm error is then in bar)."""

    def __init__(self, tau: float = 0.0):
        self.theta, self.tau = np.zeros(3), tau

    def clip(self, p):
        return np.asarray(p, np.float64)

    def observe(self):
        return Observation(M @ self.theta + B, self.theta.copy())

    def move(self, p, mean=None):
        self.theta = self.clip(p)
        return self.theta, self.observe()

    def true_position(self):
        return self.theta.copy()


def lagging(plant, command, period):
    share = 1.0 if plant.tau == 0 else 1.0 - np.exp(-period / plant.tau)
    plant.theta = plant.theta + share * (command - plant.theta)
    return command


def exact_trn(n_units: int = 6):
    """A TRN controller whose map is the plant's exact inverse: theta_s = M+ (w_s - b), A_s = M+."""
    from cortexsim.robot.controllers.settings import load_settings
    from cortexsim.robot.controllers.trn import TRNController
    settings = load_settings("robot_trn")
    settings["controller"]["n_units"] = n_units
    ctl = TRNController(settings, 3, np.stack([B - 20, B + 20]), np.array([[-2.5, 2.5]] * 3), seed=0)
    w = B + np.random.default_rng(0).uniform(-20, 20, (n_units, 4))
    pinv = np.linalg.pinv(M)
    ctl.map.initialize(w, (w - B) @ pinv.T, pinv)
    return ctl


class LinePath:
    """A straight line at constant velocity (stands in for a TargetPath): x(t) = x0 + v t in bar."""

    kind, length = "line", 1e9

    def at_time(self, t, speed):
        return np.array([0.2, -0.1, 0.3]) + speed * t * np.array([0.6, 0.0, 0.8])


def project(x):
    return M @ np.asarray(x) + B


def test_prediction_removes_the_lag_on_a_constant_velocity_target():
    """Known answer on a plant that answers within a period (d: the target's step per frame).
    Aiming at where the target is now, the error at frame k >= 1 is d (1 - g)^(k-1): the integrated
    correction slowly learns the velocity.  Aiming one period ahead, the first step is missed as
    well (no velocity seen yet), and what the correction learned from it decays: g d (1 - g)^(k-2)
    for k >= 2, smaller by g / (1 - g)."""
    g, speed_mm_s, period, n = 0.4, 500.0, 0.1, 12
    line = LinePath()
    d = pixel_error(project(line.at_time(period, speed_mm_s / 1000)), project(line.at_time(0.0, speed_mm_s / 1000)))
    runs = {h: T.track(LinearPlant(), T.TRNTracker(exact_trn(), g, 1), line, speed_mm_s, project, period=period,
                       laps=n * period * speed_mm_s / 1000 / line.length, horizon=h, warmup_s=0.0, actuate=lagging)
            for h in (0.0, 1.0)}
    no_pred, pred = np.array(runs[0.0].error_px), np.array(runs[1.0].error_px)
    assert len(no_pred) == n and d > 1.0
    tol = 1e-4 * d        # the map computes in float32
    assert no_pred[0] == pytest.approx(0.0, abs=tol)
    k = np.arange(1, n)
    assert np.allclose(no_pred[1:], d * (1 - g) ** (k - 1), atol=tol)
    assert pred[0] == pytest.approx(0.0, abs=tol) and pred[1] == pytest.approx(d, abs=tol)
    assert np.allclose(pred[2:], g * d * (1 - g) ** (k[1:] - 2), atol=tol)
    assert np.all(pred[2:] < no_pred[2:])


def test_prediction_reduces_lag_on_a_lagging_plant():
    """With an arm that needs several periods to answer, the lag remains; the prediction shrinks it."""
    speed_mm_s, n = 500.0, 40
    errors = {}
    for h in (0.0, 1.0):
        line = LinePath()
        run = T.track(LinearPlant(tau=0.3), T.TRNTracker(exact_trn(), 0.3, 1), line, speed_mm_s, project,
                      period=0.1, laps=n * 0.1 * speed_mm_s / 1000 / line.length, horizon=h, warmup_s=0.0,
                      actuate=lagging)
        errors[h] = run.summary()["mean_px"]
    assert errors[0.0] > 0.1 and errors[1.0] < 0.8 * errors[0.0]


def test_tracking_loop_on_the_arm_without_cameras(generator):
    """A tiny untrained TRN and the DLS baseline track a few frames of the workspace circle on
    the simulated arm (analytic projection instead of rendering): the records line up."""
    from cortexsim.robot.controllers import load_settings
    from cortexsim.robot.controllers.dls import DLSController
    from cortexsim.robot.controllers.plant import ArmPlant
    from cortexsim.robot.controllers.settings import command_box, pressure_box
    from cortexsim.robot.controllers.trn import TRNController

    settings = load_settings("robot_trn")
    settings["controller"].update(n_units=8, n_corrections=1)
    path = T.workspace_path("circle", generator)
    outline = np.array([generator.project(x) for x in path.position(np.linspace(0, path.length, 20))])
    trackers = {"trn": T.TRNTracker(TRNController(settings, 3, np.stack([outline.min(0), outline.max(0)]),
                                                  pressure_box(settings), seed=0), 0.5, 1)}
    dls_settings = load_settings("robot_dls")
    dls_settings["controller"]["n_corrections"] = 1
    trackers["dls"] = T.DLSTracker(DLSController(dls_settings), 0.5)
    speed, n = 100.0, 5
    for name, tracker in trackers.items():
        plant = ArmPlant(settings["arm_preset"], command_box(settings), seed=1, settle_time=1.0, cameras=False)
        try:
            run = T.track(plant, tracker, path, speed, generator.project, laps=n * 0.1 * speed / 1000 / path.length,
                          warmup_s=0.1)
        finally:
            plant.close()
        assert len(run.time) == len(run.error_px) == len(run.error_mm) == n
        assert np.allclose(np.diff(run.time), 0.1)
        # The recorded target is the path's projection at each frame's time.
        expected = np.array([generator.project(path.at_time(t, speed / 1000)) for t in run.time])
        assert np.allclose(run.target_px, expected)
        assert np.allclose(run.error_px, [pixel_error(g, u) for g, u in zip(run.gripper_px, run.target_px)])
        summary = run.summary()
        assert summary["n_frames"] == n - 1 and np.isfinite(summary["mean_px"])
        assert summary["p90_px"] >= np.median(run.error_px[1:]) - 1e-12
