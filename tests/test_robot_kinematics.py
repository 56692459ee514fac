"""The arm's public kinematic API, the one kinematics module, the one servo law, robot outputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cortexsim.robot.arm import SoftArm
from cortexsim.robot.grasp_task import LOOK_POSE, gripper_geometry
from cortexsim.robot.kinematics import ArmKinematics, hand_down
from cortexsim.robot.scene import DOF_NAMES, SCENES_DIR, load_preset
from cortexsim.robot.servo import JointServo, ServoLaw

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_kinematics')


@pytest.fixture(scope="module")
def arm():
    return SoftArm(SCENES_DIR / "softarm.toml")


def test_set_joint_angles_and_encoders(arm):
    arm.set_joint_angles(LOOK_POSE)
    assert np.allclose(arm.encoder_angles(), LOOK_POSE, atol=1e-3)   # within an encoder count
    arm.set_joint_angles([0.1], dofs=["elbow"])
    assert arm.encoder_angles()[DOF_NAMES.index("elbow")] == pytest.approx(0.1, abs=1e-3)
    assert arm.joint_ranges(["elbow"]).shape == (1, 2)
    assert np.array_equal(arm.joint_ranges()[DOF_NAMES.index("elbow")], arm.joint_ranges(["elbow"])[0])
    with pytest.raises(ValueError):
        arm.set_joint_angles([0.0, 0.0])
    with pytest.raises(ValueError):
        arm.set_joint_angles([0.0], dofs=["knee"])
    with pytest.raises(ValueError):
        arm.set_muscle_pressures(np.zeros(3))
    arm.reset(0)


def test_old_angle_names_are_deprecated_aliases(arm):
    with pytest.warns(DeprecationWarning, match="encoder_angles"):
        assert np.array_equal(arm.all_joint_angles(), arm.encoder_angles())
    with pytest.warns(DeprecationWarning, match="driven_encoder_angles"):
        assert np.array_equal(arm.joint_angles(), arm.driven_encoder_angles())


def test_kinematic_copy_agrees_with_the_arm_and_leaves_it_alone(arm):
    q = hand_down(0.2, 1.2, 1.3, 0.4)
    before = arm.data.qpos.copy()
    centre, yaw = ArmKinematics(arm).grasp_geometry(q)
    assert np.array_equal(arm.data.qpos, before)
    arm.set_joint_angles(q)
    live_centre, live_yaw = gripper_geometry(arm)
    assert np.allclose(centre, live_centre, atol=1e-12) and yaw == pytest.approx(live_yaw, abs=1e-12)
    arm.reset(0)


def test_the_three_inverse_kinematics(arm):
    kin = ArmKinematics(arm)
    pitch, elbow, res = kin.hand_down_pose(0.4, 0.05)
    centre, _ = kin.grasp_geometry(hand_down(0.0, pitch, elbow, 0.0))
    assert res < 1e-6 and centre[0] == pytest.approx(0.4, abs=1e-6) and centre[2] == pytest.approx(0.05, abs=1e-6)
    q, err = kin.horizontal_grasp_pose(np.array([0.45, -0.1, 0.13]), arm.encoder_angles())
    _, R = kin.grasp_frame(q)
    assert err < 2e-3 and abs(R[2, 0]) < 0.05          # the fingers close horizontally
    target = arm.gripper_position() + [0.02, 0.0, -0.02]
    site = ArmKinematics(arm)
    site.set(site.reach_site(target, damping=0.02, iterations=100))
    assert np.linalg.norm(site.data.site_xpos[arm.model.site("gripper_site").id] - target) < 1e-4


def test_one_servo_law_for_the_baseline_and_the_grasp(arm):
    law = ServoLaw.from_preset(arm.preset, DOF_NAMES)
    servo = JointServo(arm)
    assert np.array_equal(servo.gain, law.gain) and np.all(law.gain > 0)
    from cortexsim.robot.controllers.dls import DLSController
    from cortexsim.robot.controllers.settings import load_settings
    s = load_settings(SCENES_DIR / "robot_dls.toml")
    dls = DLSController(s)
    three = ServoLaw.from_preset(load_preset(SCENES_DIR / "softarm_3dof.toml"), s["arm_preset"]["control"]["driven"])
    assert np.array_equal(dls.bar_per_rad, three.gain) and np.array_equal(dls.neutral, three.neutral)
    q = np.array([0.1, 0.2, 0.3])
    assert np.array_equal(three.correct(three.first_command(q), q, q), three.first_command(q))


def test_robot_outputs_are_atomic_and_carry_provenance(tmp_path):
    from cortexsim.robot.output import write_atomic, write_sidecar

    out = tmp_path / "sub" / "x.txt"
    write_atomic(out, lambda tmp: tmp.write_text(tmp.suffix))
    assert out.read_text() == ".txt"
    with pytest.raises(RuntimeError):
        write_atomic(tmp_path / "y.txt", lambda tmp: (_ for _ in ()).throw(RuntimeError("no")))
    assert not (tmp_path / "y.txt").exists()
    side = json.loads(write_sidecar(out, {"seed": 1}).read_text())
    assert side["seed"] == 1 and side["output"] == "x.txt" and {"mujoco", "opencv", "MUJOCO_GL"} <= set(side["versions"])
