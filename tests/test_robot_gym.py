"""The Gymnasium environments (cortexsim/SoftArmReach-v0) and the controllers as policies in them."""

from __future__ import annotations

import json
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from cortexsim.errors import ConfigError
from cortexsim.robot import CommandError, gl
from cortexsim.robot.cli import main
from cortexsim.robot.controllers import build_controller, load_settings, make_plant, make_targets
from cortexsim.robot.controllers.evaluation import evaluate_controller
from cortexsim.robot.controllers.store import load_controller
from cortexsim.robot.env import REACH_ID, SoftArmEnv, SoftArmReachEnv, register
from cortexsim.robot.policies import RandomPolicy, evaluate_policy, run_episode
from cortexsim.robot.scene import SCENES_DIR
from robot_tiny import write_tiny_preset

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_gym')

GL_OK, GL_REASON = gl.available()
needs_gl = pytest.mark.skipif(not GL_OK, reason=f"no OpenGL for the cameras: {GL_REASON}")
# The only warning check_env may give: the action box is in bar, not normalised to [-1, 1].
ALLOWED_WARNING = "we recommend using a symmetric and normalized space"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A tiny TRN preset with three corrections and the adaptive gain (more of the loop exercised)."""
    p = write_tiny_preset(tmp_path_factory.mktemp("tiny") / "tiny.toml", n_units=10, n_steps=6, settle_time=1.5)
    p.write_text(p.read_text().replace("n_corrections = 1", "n_corrections = 3\nbacktrack = true"))
    return p


def _other_kind(tiny_path, tmp_path, controller: str):
    """The tiny preset's arm and workspace with another controller section."""
    text = tiny_path.read_text().split("[controller]")[0] + "[controller]\n" + controller
    path = tmp_path / "other.toml"
    path.write_text(text)
    return path


def _check(env, **options) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, **options)
    unexpected = [str(w.message) for w in caught if ALLOWED_WARNING not in str(w.message)]
    assert not unexpected, unexpected


def test_registered_idempotently():
    assert gymnasium.spec(REACH_ID).entry_point == "cortexsim.robot.env:SoftArmReachEnv"
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # a second registration would warn "Overriding environment"
        register()


def test_check_env_without_cameras(tiny):
    env = gymnasium.make(REACH_ID, preset=str(tiny), cameras=False).unwrapped
    try:
        _check(env, skip_render_check=True)
        assert set(env.observation_space.spaces) == {"gripper_px", "joint_angles", "target_px"}
        assert env.action_space.shape == (3,)
    finally:
        env.close()


@needs_gl
def test_check_env_with_cameras_and_rendering(tiny):
    env = gymnasium.make(REACH_ID, preset=str(tiny), render_mode="rgb_array").unwrapped
    try:
        _check(env)
        env.reset(seed=1)
        frame = env.render()
        w, h = env.plant.image_size
        assert frame.shape == (h, 2 * w, 3) and frame.dtype == np.uint8
        used = env.arm.cameras
    finally:
        env.close()
    # the GL context was released: the arm would open new cameras to render again
    assert env.arm.cameras is not used
    env.arm.close()


def test_seeds_give_episodes_and_none_fresh_entropy(tiny):
    env = SoftArmReachEnv(tiny, cameras=False)
    try:
        runs = []
        for _ in range(2):
            obs, _ = env.reset(seed=5)
            runs.append((obs, env.step([0.5, -0.5, 0.2])[0]))
        for a, b in zip(*runs):
            assert all(np.array_equal(a[k], b[k]) for k in a)
        drawn = {tuple(env.reset()[0]["target_px"]) for _ in range(2)}
        fresh = SoftArmReachEnv(tiny, cameras=False)
        drawn.add(tuple(fresh.reset()[0]["target_px"]))
        fresh.close()
        assert len(drawn) == 3
    finally:
        env.close()


def test_bad_actions_and_options_get_one_clear_error(tiny):
    env = SoftArmReachEnv(tiny, cameras=False)
    try:
        env.reset(seed=0)
        with pytest.raises(CommandError, match=r"action: must be finite.*3 pressure differences"):
            env.step([np.nan, 0.0, 0.0])
        with pytest.raises(CommandError, match=r"action: need 3 pressure differences.*shape \(2,\)"):
            env.step([0.0, 0.0])
        with pytest.raises(ConfigError, match="options: unknown"):
            env.reset(options={"colour": "red"})
        with pytest.raises(ConfigError, match="options.target"):
            env.reset(options={"target": ([1.0, 2.0], [0.0, 0.0, 0.0])})
        # Out of the box: clipped to it, as the controllers' plant clips.
        info = env.step([99.0, -99.0, 0.0])[4]
        assert np.array_equal(info["command"], [env.action_high[0], env.action_low[1], 0.0])
    finally:
        env.close()


def test_random_policy_is_truncated_and_variable_compliance_acts_with_means(tiny):
    env = SoftArmReachEnv(tiny, cameras=False, max_steps=2)
    try:
        episode = run_episode(env, RandomPolicy(env.action_space, seed=1), *env.reset(seed=2))
        assert episode.moves == 2 and episode.truncated and not episode.terminated
    finally:
        env.close()
    arm = SoftArmEnv(SCENES_DIR / "softarm.toml", cameras=False, settle_time=0.5)
    try:
        assert arm.action_space.shape == (10,)   # 5 differences, then 5 means
        arm.reset(seed=0)
        assert arm.step(np.r_[np.zeros(5), np.full(5, 3.0)])[1] == 0.0
    finally:
        arm.close()


def _cli_errors(capsys, *args: str) -> dict:
    capsys.readouterr()
    assert main(["evaluate", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@needs_gl
def test_trn_through_the_env_equals_evaluate(tiny, tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", str(tiny), "--steps", "4", "--out", str(run)]) == 0
    cli = _cli_errors(capsys, str(run / "controller.npz"), "--targets", "3", "--seed", "3")
    controller, meta = load_controller(run / "controller.npz")
    env = gymnasium.make(REACH_ID, preset=str(run / "controller.npz"),
                         success_px=meta["settings"]["controller"]["tolerance_px"])
    try:
        result = evaluate_policy(env, controller, env.unwrapped.targets.sample(3, seed=3), seed=3)
    finally:
        env.close()
    assert result["errors_px"] == cli["errors_px"] and result["errors_mm"] == cli["errors_mm"]
    assert result["mean_corrections"] == cli["mean_corrections"]

    # Continued learning during use: act() makes the same updates as reach(learn=True).
    settings, tol = meta["settings"], meta["settings"]["controller"]["tolerance_px"]
    direct, _ = load_controller(run / "controller.npz")
    plant, generator = make_plant(settings, 5), make_targets(settings)
    targets = generator.sample(2, seed=5)
    try:
        reached = evaluate_controller(direct, plant, targets, learn=True)
    finally:
        plant.close()
        generator.close()
    controller.policy_options = {"learn": True}
    env = SoftArmReachEnv(settings, success_px=tol)
    try:
        acted = evaluate_policy(env, controller, targets, seed=5)
    finally:
        env.close()
    assert acted["errors_px"] == reached["errors_px"]
    a, b = direct.get_state(), controller.get_state()
    assert sorted(a) == sorted(b) and all(np.array_equal(a[k], b[k]) for k in a)
    before = load_controller(run / "controller.npz")[0].get_state()
    assert not np.array_equal(before["theta"], a["theta"])   # it did learn


@needs_gl
@pytest.mark.parametrize("kind", ["kohonen", "dls"])
def test_kohonen_and_dls_through_the_env_equal_evaluate(kind, tiny, tmp_path, capsys):
    section = {"kohonen": 'kind = "kohonen"\nshape = [3, 3]\nn_steps = 5\nsigma = [1.5, 0.5]\n'
                          'epsilon = [0.5, 0.1]\nn_corrections = 3\n',
               "dls": 'kind = "dls"\nn_corrections = 3\n'}[kind]
    path = _other_kind(tiny, tmp_path, section)
    cli = _cli_errors(capsys, str(path), "--targets", "2", "--seed", "4")
    settings = load_settings(path)
    env = SoftArmReachEnv(settings, success_px=settings["controller"]["tolerance_px"])
    try:
        # The untrained controller `evaluate` builds from a preset (seed 0); DLS reads its ground
        # truth from the info passed to act.
        policy = build_controller(settings, 0, env.plant, env.targets)
        result = evaluate_policy(env, policy, env.targets.sample(2, seed=4), seed=4)
    finally:
        env.close()
    assert result["errors_px"] == cli["errors_px"] and result["errors_mm"] == cli["errors_mm"]


# ------------------------------------------------------------------ the grasp
@pytest.fixture(scope="module")
def grasp_controller():
    from cortexsim.robot.arm import SoftArm
    from cortexsim.robot.controllers.grasp import GraspController, PostureGenerator
    from cortexsim.robot.grasp_env import GRASP_PRESET

    arm = SoftArm(GRASP_PRESET)
    ctrl = GraspController(n_units=20, n_steps=60, seed=0)
    rng = np.random.default_rng(0)
    ctrl.initialize(arm, rng)
    gen = PostureGenerator(arm)
    for _ in range(60):
        ctrl.train_trial(arm, rng, gen)
    yield ctrl, arm
    arm.close()


@needs_gl
def test_grasp_env_passes_check_env():
    from cortexsim.robot.env import GRASP_ID
    env = gymnasium.make(GRASP_ID, render_mode="rgb_array", max_steps=3).unwrapped
    try:
        _check(env)
        assert env.action_space.shape == (6,) and env.observation_space["joint_angles"].shape == (5,)
    finally:
        env.close()


@needs_gl
def test_grasp_policy_through_the_env_equals_run_grasp(grasp_controller):
    from cortexsim.robot.env import GRASP_ID
    from cortexsim.robot.grasp_env import GraspPolicy
    from cortexsim.robot.grasp_task import run_grasp, sample_object_pose

    ctrl, arm = grasp_controller
    pose = sample_object_pose(np.random.default_rng([777, 0]))
    direct = run_grasp(ctrl, arm, pose, seed=0)
    env = gymnasium.make(GRASP_ID)
    try:
        obs, info = env.reset(seed=0, options={"arm_seed": 0, "object_pose": (pose.x, pose.y, pose.yaw)})
        episode = run_episode(env, GraspPolicy(ctrl), obs, info)
    finally:
        env.close()
    assert episode.info["lift_m"] == direct.lift_m and episode.info["is_success"] == direct.success
    assert episode.terminated == direct.success and episode.moves == 4
