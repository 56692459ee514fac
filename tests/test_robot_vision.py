"""Cameras and vision: detected gripper centroid vs the analytic pinhole projection."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

import cortexsim.robot  # noqa: F401  (chooses MUJOCO_GL before mujoco renders)
from cortexsim.errors import RenderingError
from cortexsim.robot import SoftArm, gl
from cortexsim.robot.cameras import project_points, project_sphere_centroid, sphere_visible_fraction
from cortexsim.robot.vision import blob_centroid, jpeg_round_trip, locate_gripper, red_mask

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_vision')

GL_OK, GL_REASON = gl.available()
needs_gl = pytest.mark.skipif(not GL_OK, reason=f"rendering tests skipped: {GL_REASON}")

# Poses of the reaching workspace (the full joint ranges mostly point the gripper out of view).
POSE_RANGES = {"shoulder_yaw": (-0.9, 0.9), "shoulder_pitch": (0.0, 1.5), "elbow": (0.3, 2.3),
               "wrist": (-0.6, 1.6), "gripper_roll": (-1.8, 1.8)}


def test_pixel_convention_centre_of_pixel_is_half_integer():
    mask = np.zeros((24, 32), bool)
    mask[10, 20] = True
    det = blob_centroid(mask, min_area=1)
    assert (det.u, det.v) == (20.5, 10.5)
    mask[10:12, 20:22] = True  # 2x2 block: centre on the shared corner
    det = blob_centroid(mask, min_area=1)
    assert (det.u, det.v) == (21.0, 11.0)


def test_blob_too_small_or_touching_border_is_not_visible():
    mask = np.zeros((24, 32), bool)
    assert not blob_centroid(mask).visible and np.isnan(blob_centroid(mask).u)
    mask[0:4, 5:9] = True  # cut by the top edge: centroid would be biased
    assert not blob_centroid(mask, min_area=1).visible


def test_red_separation_in_hsv():
    img = np.zeros((8, 8, 3), np.uint8)
    img[2, 2] = (230, 20, 20)    # red
    img[3, 3] = (20, 20, 230)    # blue
    img[4, 4] = (200, 180, 180)  # pale (low saturation)
    img[5, 5] = (220, 20, 60)    # crimson: hue just below 360 deg, still red
    mask = red_mask(img)
    assert mask[2, 2] and mask[5, 5] and not mask[3, 3] and not mask[4, 4] and mask.sum() == 2


def test_rendering_error_names_the_packages(monkeypatch):
    monkeypatch.setattr(gl, "_status", gl.GLStatus(None, False, "MUJOCO_GL=egl: no display"))
    with pytest.raises(RenderingError, match="libosmesa6.*libegl1"):
        gl.require()


@pytest.fixture(scope="module")
def arm():
    a = SoftArm()
    yield a
    a.close()


def _set_pose(arm: SoftArm, rng: np.random.Generator) -> None:
    arm.set_joint_angles([rng.uniform(*POSE_RANGES[name]) for name in cortexsim.robot.scene.DOF_NAMES])


@needs_gl
def test_observe_shapes_and_agreement(arm):
    arm.reset(0)
    obs = arm.observe()
    assert len(obs["images"]) == 2
    assert all(img.shape == (240, 320, 3) and img.dtype == np.uint8 for img in obs["images"])
    truth = arm.cameras.project(arm.data, arm.gripper_position())
    assert obs["gripper_px"].shape == (4,)
    assert np.all(np.abs(obs["gripper_px"] - truth) < 1.5)  # neutral pose: seen by both


@needs_gl
def test_centroid_agrees_with_pinhole_projection(arm):
    m, d = arm.model, arm.data
    cams = arm.cameras
    rng = np.random.default_rng(11)
    errors, plain = [], []
    margin = 12  # pixels: the whole marker inside the frame
    for _ in range(80):
        _set_pose(arm, rng)
        frames = cams.render(d)
        for cam_id, frame in zip(cams.ids, frames):
            expected = project_sphere_centroid(m, d, cam_id, arm.gripper_position(), arm.marker_radius,
                                               cams.width, cams.height)
            inside = (margin < expected[0] < cams.width - margin) and (margin < expected[1] < cams.height - margin)
            if not inside or sphere_visible_fraction(m, d, cam_id, arm.marker_geom_id) < 1.0:
                continue
            det = locate_gripper(jpeg_round_trip(frame, 90), arm.gripper_threshold)
            assert det.visible
            errors.append(np.hypot(det.u - expected[0], det.v - expected[1]))
            centre = project_points(m, d, cam_id, arm.gripper_position(), cams.width, cams.height)
            plain.append(np.hypot(det.u - centre[0], det.v - centre[1]))
    errors = np.array(errors)
    assert len(errors) >= 40, "too few unoccluded views to test"
    assert errors.max() < 0.5, f"max {errors.max():.3f} px over {len(errors)} views"


@needs_gl
def test_hidden_gripper_is_not_visible(arm):
    m, d = arm.model, arm.data
    cams = arm.cameras
    rng = np.random.default_rng(5)
    hidden = 0
    for _ in range(2000):  # full joint ranges: the arm can fold in front of its gripper
        arm.set_joint_angles([rng.uniform(*r) for r in arm.joint_ranges()])
        for cam_id in cams.ids:
            uv = project_points(m, d, cam_id, arm.gripper_position(), cams.width, cams.height)
            inside = 20 <= uv[0] < cams.width - 20 and 20 <= uv[1] < cams.height - 20
            if inside and sphere_visible_fraction(m, d, cam_id, arm.marker_geom_id) == 0.0:
                frame = cams.render(d)[cams.ids.index(cam_id)]
                det = locate_gripper(jpeg_round_trip(frame, 90), arm.gripper_threshold)
                assert not det.visible and np.isnan(det.u) and np.isnan(det.v)
                hidden += 1
        if hidden >= 3:
            break
    assert hidden >= 3, "found no pose that hides the gripper"
    # Out of view: the arm stretched straight up lifts the gripper above both frames.
    arm.set_joint_angles((0.0, -0.4, 0.0, 0.0, 0.0))
    for cam_id in cams.ids:
        uv = project_points(m, d, cam_id, arm.gripper_position(), cams.width, cams.height)
        assert uv[1] < 0  # above the top edge
    assert np.all(np.isnan(arm.observe()["gripper_px"]))


@needs_gl
def test_cli_demo_writes_strip_and_sidecar(tmp_path):
    from cortexsim.robot.cli import main
    out = tmp_path / "demo.png"
    assert main(["demo", "--out", str(out), "--moves", "2", "--move-time", "0.5", "--seed", "3"]) == 0
    import cv2
    img = cv2.imread(str(out))
    assert img.shape == (2 * 240, 2 * 320, 3)
    side = json.loads((tmp_path / "demo.png.json").read_text())
    assert side["seed"] == 3 and side["versions"]["mujoco"] == mujoco.__version__
    assert not list(tmp_path.glob(".demo*"))  # no temp file left behind
    assert main(["demo", "--out", str(tmp_path / "demo.gif")]) == 2


def test_env_reset_step_without_rendering():
    from cortexsim.robot.env import SoftArmEnv
    env = SoftArmEnv(cortexsim.robot.scene.THREE_DOF_PRESET, render=False, settle_time=2.0)
    obs, info = env.reset(seed=1)
    assert obs["gripper_px"].shape == (4,) and obs["joint_angles"].shape == (3,)
    assert env.action_low.shape == (3,)  # fixed compliance: differences only
    obs2, reward, terminated, truncated, info = env.step([1.0, 0.5, 0.0])
    assert not np.allclose(obs2["joint_angles"], obs["joint_angles"])
    assert np.linalg.norm(info["gripper_position"] - env.arm.gripper_position()) == 0.0
