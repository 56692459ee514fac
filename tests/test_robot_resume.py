"""An interrupted and resumed training equals an uninterrupted one (the checkpoint holds the whole world)."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.io import load_npz
from cortexsim.robot.arm import SoftArm
from cortexsim.robot.controllers import load_settings
from cortexsim.robot.controllers.plant import ArmPlant
from cortexsim.robot.controllers.training import train
from robot_tiny import write_tiny_preset

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_resume')

STEPS = 4


@pytest.fixture(scope="module")
def settings(tmp_path_factory):
    p = tmp_path_factory.mktemp("preset") / "tiny.toml"
    write_tiny_preset(p, n_units=8, n_steps=4, settle_time=1.0)
    s = load_settings(p)
    # A drift fast enough to matter within a few trials, with ageing: its state must carry over too.
    s["arm_preset"]["drift"].update(stationary_std=0.1, time_constant=5.0, aging_rate=2.0)
    return s


@pytest.fixture(scope="module")
def uninterrupted(settings, tmp_path_factory):
    out = tmp_path_factory.mktemp("through")
    return load_npz(train(settings, STEPS, 3, out, checkpoint_every=100))


def _assert_same(a: tuple, b: tuple) -> None:
    arrays_a, meta_a = a
    arrays_b, meta_b = b
    assert sorted(arrays_a) == sorted(arrays_b)
    for key in arrays_a:
        assert np.array_equal(arrays_a[key], arrays_b[key]), key
    assert meta_a["trial_errors_px"] == meta_b["trial_errors_px"]
    assert meta_a["trials_done"] == meta_b["trials_done"] == STEPS
    assert meta_a["plant_moves"] == meta_b["plant_moves"]


def test_resumed_training_equals_uninterrupted_training(settings, uninterrupted, tmp_path):
    train(settings, STEPS // 2, 3, tmp_path, checkpoint_every=100)
    resumed = load_npz(train(None, STEPS, 0, tmp_path, resume=True))
    _assert_same(uninterrupted, resumed)
    # The arm's state did matter: the drift moved the gains and the arm's clock ran on.
    drift = __import__("json").loads(str(resumed[0]["world_drift"]))
    assert np.ptp(drift["gains"]) > 0.01


def test_ctrl_c_in_the_middle_of_a_trial_resumes_exactly(settings, uninterrupted, tmp_path, monkeypatch):
    """Interrupted inside trial 3 (after some of its movements): the checkpoint is the end of
    trial 2 and the resumed run redoes trial 3 from there."""
    real_move = ArmPlant.move
    calls = {"n": 0}

    def move(self, pressures):
        calls["n"] += 1
        if calls["n"] == 2 * 3 + 2:   # trials are 3 movements: the 2nd movement of trial 3
            raise KeyboardInterrupt
        return real_move(self, pressures)

    monkeypatch.setattr(ArmPlant, "move", move)
    with pytest.raises(KeyboardInterrupt):
        train(settings, STEPS, 3, tmp_path, checkpoint_every=100)
    monkeypatch.setattr(ArmPlant, "move", real_move)
    _, meta = load_npz(tmp_path / "checkpoint.npz")
    assert meta["trials_done"] == 2 and meta["has_world"]
    _assert_same(uninterrupted, load_npz(train(None, None, 0, tmp_path, resume=True)))


def test_a_fresh_arm_would_not_give_the_same_result(settings, uninterrupted, tmp_path):
    """Guard that the test above can fail: resuming without the stored world differs."""
    import cortexsim.robot.controllers.training as training

    train(settings, STEPS // 2, 3, tmp_path, checkpoint_every=100)
    original = training.load_world
    try:
        training.load_world = lambda path: None     # as an old checkpoint: no world stored
        arrays, meta = load_npz(train(None, STEPS, 0, tmp_path, resume=True))
    finally:
        training.load_world = original
    a = uninterrupted[0]
    assert not all(np.array_equal(a[k], arrays[k]) for k in a if k.startswith("state_"))


def test_arm_state_round_trip_continues_bit_identically(settings):
    preset = settings["arm_preset"]
    commands = np.random.default_rng(1).uniform(-1.5, 1.5, (4, 3))
    a = SoftArm(preset)
    a.reset(5)
    for c in commands[:2]:
        a.command(None, c)
        a.settle(1.0, 2e-3)
    state = a.get_state()
    b = SoftArm(preset)
    b.reset(6)                    # another seed: its own drift and ageing rates, overwritten
    b.set_state(state)
    for arm in (a, b):
        for c in commands[2:]:
            arm.command(None, c)
            arm.step(0.7)
    assert a.time == b.time
    assert np.array_equal(a.data.qpos, b.data.qpos) and np.array_equal(a.data.act, b.data.act)
    assert np.array_equal(a.drift.gains, b.drift.gains) and np.array_equal(a.hysteresis.z, b.hysteresis.z)
    a.close()
    b.close()


def test_a_state_of_another_arm_is_refused(settings):
    from cortexsim.errors import ConfigError
    a = SoftArm(settings["arm_preset"])
    state = a.get_state()
    state["physics"] = state["physics"][:-1]
    with pytest.raises(ConfigError, match="physics"):
        a.set_state(state)


def test_env_state_round_trip():
    from cortexsim.robot.env import SoftArmEnv
    from cortexsim.robot.scene import SCENES_DIR

    envs = [SoftArmEnv(SCENES_DIR / "softarm_3dof.toml", settle_time=1.0, render=False) for _ in range(2)]
    envs[0].reset(seed=2)
    envs[0].step([0.5, 0.2, -0.3])
    envs[1].reset(seed=7)
    envs[1].set_state(envs[0].get_state())
    obs = [env.step([-0.5, 0.2, 0.3])[0]["gripper_px"] for env in envs]
    assert np.array_equal(obs[0], obs[1]) and envs[1]._steps == 2
    for env in envs:
        env.close()
