"""The learned grasp: blue vision with orientation, the per-unit roll output, place-and-look learning."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import cortexsim.robot  # noqa: F401  (chooses MUJOCO_GL before mujoco renders)
from cortexsim.errors import ConfigError
from cortexsim.models.local_linear import LocalLinearMap
from cortexsim.robot import gl
from cortexsim.robot.arm import SoftArm
from cortexsim.robot.scene import SCENES_DIR
from cortexsim.robot.vision import (BLUE, ColourThreshold, RedThreshold, blob_orientation, colour_mask,
                          jpeg_round_trip, locate_object, red_mask)

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_grasp_learned')

GL_OK, GL_REASON = gl.available()
needs_gl = pytest.mark.skipif(not GL_OK, reason=f"rendering tests skipped: {GL_REASON}")
GRASP_PRESET = SCENES_DIR / "softarm_grasp.toml"


# ------------------------------------------------------------------ vision
def test_colour_threshold_rejects_bad_values():
    with pytest.raises(ConfigError):
        ColourThreshold(hue_half_width_deg=0.0)
    with pytest.raises(ConfigError):
        ColourThreshold(min_saturation=300)
    with pytest.raises(ConfigError):
        ColourThreshold(min_area=0)


def test_red_preset_is_the_old_wrapping_rule():
    # Every OpenCV hue at full saturation and value: red = hue <= 10 or hue >= 170 (20 deg each side).
    hsv = np.zeros((1, 180, 3), np.uint8)
    hsv[0, :, 0] = np.arange(180)
    hsv[0, :, 1:] = 255
    rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    back = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[0, :, 0]
    expected = (back <= 10) | (back >= 170)
    assert np.array_equal(red_mask(rgb)[0], expected)
    assert np.array_equal(colour_mask(rgb, RedThreshold())[0], expected)
    blue = colour_mask(rgb, BLUE)[0]
    assert not (blue & expected).any() and blue[int(225 / 2)]


def test_principal_axis_of_a_drawn_bar():
    for deg in (-60.0, -5.0, 30.0, 89.0):
        img = np.zeros((200, 200), np.uint8)
        a = math.radians(deg)
        d = np.array([math.cos(a), math.sin(a)]) * 60
        c = np.array([100.0, 100.0])
        cv2.line(img, tuple(int(round(v)) for v in c - d), tuple(int(round(v)) for v in c + d), 255, 9)
        det = blob_orientation(img > 0)
        err = (det.angle - a + math.pi / 2) % math.pi - math.pi / 2
        assert abs(math.degrees(err)) < 1.0 and det.elongation > 4


@needs_gl
def test_blue_detector_finds_standing_cylinder_at_its_projection():
    arm = SoftArm(SCENES_DIR / "softarm.toml")
    frames = [jpeg_round_trip(f, 90) for f in arm.cameras.render(arm.data)]
    centre = arm.data.body("cylinder").xpos.copy()
    proj = arm.cameras.project(arm.data, centre).reshape(2, 2)
    for f, p in zip(frames, proj):
        det = locate_object(f)
        assert det.visible
        assert math.hypot(det.u - p[0], det.v - p[1]) < 1.0
        # Standing cylinder: its image axis is near vertical (v), elongated.
        assert abs(abs(det.angle) - math.pi / 2) < math.radians(10) and det.elongation > 2
    arm.close()


@needs_gl
def test_bar_centroid_and_axis_match_the_pinhole_projection():
    from cortexsim.robot.grasp_task import place_object, sample_object_pose, view_from_look_pose
    from cortexsim.robot.kinematics import wrap_axis

    arm = SoftArm(GRASP_PRESET)
    for i in range(6):
        pose = sample_object_pose(np.random.default_rng([5, i]))
        place_object(arm, pose)
        view = view_from_look_pose(arm)
        assert view.visible
        centre = np.array([pose.x, pose.y, 0.02])
        proj = arm.cameras.project(arm.data, centre)
        assert np.all(np.hypot(*(view.pixels - proj).reshape(2, 2).T) < 1.0)
        axis = 0.06 * np.array([math.cos(pose.yaw), math.sin(pose.yaw), 0.0])
        d = arm.cameras.project(arm.data, centre + axis) - arm.cameras.project(arm.data, centre - axis)
        for cam in range(2):
            seen_err = wrap_axis(view.angles[cam] - math.atan2(d[2 * cam + 1], d[2 * cam]))
            assert abs(math.degrees(seen_err)) < 4.0
    arm.close()


# ------------------------------------------------- the further output per unit
def _aux_map(cooperation="rank", n_units=8, **kw):
    m = LocalLinearMap(n_units, 2, 1, cooperation=cooperation, n_steps=400, random_state=0, arch="cpu",
                       aux_dim=2, coop_range=(3.0, 0.3), aux_epsilon=(0.8, 0.2), **kw)
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 4), np.linspace(0, 1, 2)), -1).reshape(-1, 2)
    return m.initialize(grid[:n_units], np.zeros(1), np.zeros((1, 2)), aux=0.0)


def _aux_target(x, e):
    # The gain on the feature depends on where the input is: a per-unit function, not a global one.
    return 0.5 * x[0] + (1.0 + 2.0 * x[0]) * e[0] - e[1]


def test_aux_output_learns_a_position_dependent_function_of_the_features():
    m = _aux_map()
    rng = np.random.default_rng(1)
    test = [(rng.uniform(0, 1, 2), rng.uniform(-1, 1, 2)) for _ in range(50)]

    def err():
        return np.mean([abs(m.predict_aux(x, e) - _aux_target(x, e)) for x, e in test])

    before = err()
    for _ in range(400):
        x, e = rng.uniform(0, 1, 2), rng.uniform(-1, 1, 2)
        m.learn(x, aux_features=e, aux_target=_aux_target(x, e), adapt=False)
    after = err()
    assert after < 0.2 * before
    # Persistence: a reloaded map predicts the same further output.
    m2 = _aux_map()
    m2.set_state(m.get_state())
    x, e = test[0]
    assert m2.predict_aux(x, e) == m.predict_aux(x, e)


def test_aux_output_uses_the_cooperation_weights():
    x, e = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    alone, coop = _aux_map("none"), _aux_map("rank")
    for m in (alone, coop):
        m.learn(x, aux_features=e, aux_target=1.0, adapt=False)
    winner = int(alone.nearest(x)[0])
    others = np.delete(np.arange(alone.n_units), winner)
    assert alone.aux_theta_[winner] > 0 and np.all(alone.aux_theta_[others] == 0)
    assert np.count_nonzero(coop.aux_theta_[others]) >= 2          # the neighbours learned too
    assert coop.aux_theta_[winner] == pytest.approx(alone.aux_theta_[winner])


def test_aux_output_bad_use_is_a_clear_error():
    plain = LocalLinearMap(4, 2, 1, n_steps=10, arch="cpu").initialize(np.eye(4, 2), np.zeros(1), np.zeros((1, 2)))
    with pytest.raises(ConfigError):
        plain.predict_aux(np.zeros(2), np.zeros(2))
    m = _aux_map()
    with pytest.raises(ConfigError):
        m.predict_aux(np.zeros(2), np.zeros(3))
    state = m.get_state()
    del state["aux_grad"]
    with pytest.raises(ConfigError):
        m.set_state(state)
    with pytest.raises(ConfigError):
        LocalLinearMap(4, 2, 1, aux_dim=-1).initialize(np.eye(4, 2), np.zeros(1), np.zeros((1, 2)))


# -------------------------------------------------------- the learned grasp
@pytest.fixture(scope="module")
def trained():
    from cortexsim.robot.controllers.grasp import GraspController, PostureGenerator
    from cortexsim.robot.grasp_task import evaluate_kinematic, sample_object_pose

    arm = SoftArm(GRASP_PRESET)
    poses = [sample_object_pose(np.random.default_rng([777, i])) for i in range(10)]
    ctrl = GraspController(n_units=30, n_steps=120, seed=0)
    rng = np.random.default_rng(0)
    ctrl.initialize(arm, rng)
    gen = PostureGenerator(arm)
    before = evaluate_kinematic(ctrl, arm, poses, gen)
    for _ in range(120):
        ctrl.train_trial(arm, rng, gen)
    after = evaluate_kinematic(ctrl, arm, poses, gen)
    yield arm, ctrl, poses, before, after
    arm.close()


@needs_gl
def test_learned_roll_and_position_beat_half_the_untrained_error(trained):
    _, _, _, before, after = trained
    assert after["mean_orientation_error_deg"] < 0.5 * before["mean_orientation_error_deg"]
    assert after["mean_orientation_error_deg"] < 12.0
    assert after["mean_position_error_mm"] < 0.5 * before["mean_position_error_mm"]
    assert after["mean_position_error_mm"] < 10.0


@needs_gl
def test_learned_grasp_lifts_the_bar(trained):
    from cortexsim.robot.grasp_task import run_grasp

    arm, ctrl, poses, _, _ = trained
    result = run_grasp(ctrl, arm, poses[0], seed=0)
    assert result.success and result.lift_m > 0.04
    assert result.orientation_error_deg < 15.0


@needs_gl
def test_grasp_controller_state_round_trip(trained):
    from cortexsim.robot.controllers.grasp import GraspController
    from cortexsim.robot.grasp_task import place_object, view_from_look_pose

    arm, ctrl, poses, _, _ = trained
    place_object(arm, poses[1])
    view = view_from_look_pose(arm)
    copy = GraspController(n_units=30, n_steps=120, seed=0)
    copy.set_state(ctrl.get_state())
    for a, b in zip(ctrl.plan(view), copy.plan(view)):
        assert np.array_equal(a, b)
