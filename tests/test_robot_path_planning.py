"""Path planning around an obstacle (robot/obstacles.py, robot/free_space.py, robot/path_planning.py).

Tiny maps only: the planner on hand-made and small learned graphs with a known obstacle, the
contact detector on poses known to touch or clear the block, the scene preset, the stereo
triangulation and the segment test against independent answers.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from cortexsim.errors import ConfigError
from cortexsim.manifolds import MouseRoom
from cortexsim.robot.scene import load_preset

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_path_planning')

OBSTACLE_PRESET = "softarm_3dof_obstacle"


@pytest.fixture(scope="module")
def arm():
    from cortexsim.robot.obstacles import WatchedArm
    a = WatchedArm(load_preset(OBSTACLE_PRESET))
    yield a
    a.close()


def pose(arm, yaw: float, elbow: float, wrist: float) -> mujoco.MjData:
    """A kinematic copy of ``arm`` at the driven angles, collisions detected (mj_forward)."""
    d = mujoco.MjData(arm.model)
    d.qpos[:] = arm.data.qpos
    for name, q in (("shoulder_yaw", yaw), ("elbow", elbow), ("wrist", wrist)):
        d.qpos[arm.model.jnt_qposadr[arm.model.joint(name).id]] = q
    mujoco.mj_forward(arm.model, d)
    return d


# ------------------------------------------------------------------- planner
def test_planner_takes_the_shorter_way_round_on_a_hand_made_graph():
    from cortexsim.robot.path_planning import plan_waypoints
    # a square of units round an obstacle at the centre: via (0, 1) is shorter than via (1.5, 0)
    units = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.5, 0.0]])
    edges = np.array([[0, 1], [1, 2], [0, 3], [2, 3]])
    start, goal = np.array([0.0, -0.1]), np.array([1.0, 1.1])
    wp = plan_waypoints(units, edges, start, goal, max_step=5.0, deviation=0.05)
    np.testing.assert_allclose(wp, [[0.0, 1.0], [1.0, 1.0], [1.0, 1.1]])   # (0, 0) lies on a chord
    # a looser deviation skips the corner unit (1, 1), 0.0995 from the chord; a short step keeps all
    np.testing.assert_allclose(plan_waypoints(units, edges, start, goal, 5.0, 0.2), [[0.0, 1.0], [1.0, 1.1]])
    np.testing.assert_allclose(plan_waypoints(units, edges, start, goal, 0.5, 0.2),
                               [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 1.1]])
    # no connection: no waypoints
    assert plan_waypoints(units, np.array([[0, 1]]), units[0], units[2], 0.1).shape == (0, 2)


def test_planned_path_on_a_tiny_learned_map_avoids_the_obstacle():
    from cortexsim.graph import path_length
    from cortexsim.robot.path_planning import plan_waypoints

    room = MouseRoom(obstacles=((0.35, 0.2, 0.65, 1.1),))      # a wall from the top, a gap below
    rng = np.random.default_rng(0)
    x = room.sample(20_000, rng).astype(np.float64)
    # a tiny map: 150 units on free samples, joined by the competitive Hebbian rule (each
    # sample joins its nearest and second nearest unit; Martinetz & Schulten 1994)
    w = x[rng.choice(len(x), 200, replace=False)]
    nearest2 = np.argsort(((x[:, None, :] - w[None]) ** 2).sum(-1), axis=1)[:, :2]
    e = np.unique(np.sort(nearest2, axis=1), axis=0)
    start, goal = np.array([0.15, 0.8]), np.array([0.85, 0.8])
    assert not room.segment_is_free(start, goal)              # the straight line crosses the wall
    wp = plan_waypoints(w, e, start, goal, max_step=0.1, deviation=0.01)
    route = np.vstack([start, wp])
    assert room.path_is_free(route)
    np.testing.assert_allclose(route[-1], goal)
    assert path_length(route) <= 1.25 * room.shortest_path_length(start, goal)
    # thinned: fewer waypoints than the graph path has units
    assert len(wp) < len(plan_waypoints(w, e, start, goal, max_step=1e-9, deviation=0.0))


# --------------------------------------------------------- contact detector
def test_contact_detector_flags_a_touching_pose_and_not_a_clear_one(arm):
    c = arm.contacts
    names = {arm.model.geom(int(g)).name for g in c.arm_geoms}
    assert {"forearm", "hand", "gripper_marker", "finger_left"} <= names and "obstacle" not in names
    hit = pose(arm, 0.0, 1.6, 0.5)        # forearm and hand down through the block
    clear = pose(arm, 0.6, 0.8, 0.5)      # turned away and raised
    assert c.touching(hit) and c.distance(hit) < 0
    assert not c.touching(clear) and c.distance(clear) > 0.05
    # MuJoCo's collision detection (contacts) and its distance query agree on random poses
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(150):
        d = pose(arm, rng.uniform(-0.6, 0.6), rng.uniform(0.6, 2.0), rng.uniform(-0.3, 1.4))
        dist = c.distance(d)
        if abs(dist) > 1e-3:
            assert c.touching(d) == (dist < 0)
            seen.add(dist < 0)
    assert seen == {True, False}


def test_watched_arm_counts_contacts_of_a_movement_into_the_block():
    from cortexsim.robot.obstacles import WatchedArm
    a = WatchedArm(load_preset(OBSTACLE_PRESET))
    a.clear_watch()
    a.command(None, [0.0, 2.5, 0.0])      # elbow flexes: gripper and hand come down on the block
    a.step(1.5)
    assert a.contacts_seen > 0
    assert len(a.path) > 2
    a.reset(0)
    a.clear_watch()
    a.command(None, [2.5, -2.5, 0.0])     # turn aside and stretch: never near it
    a.step(1.5)
    assert a.contacts_seen == 0
    a.close()


def test_exploration_marks_every_penetrating_sample_as_touching(arm):
    from cortexsim.robot.free_space import explore
    arm.reset(0)
    arm.clear_watch()
    box = np.array([[-2.5, 2.5]] * 3)
    exp = explore(arm, box, 6, 0.3, 0.05, np.random.default_rng(3))
    n = 6 * 6
    assert exp.positions.shape == (n, 3) and exp.pixels.shape == (n, 4) and exp.joints.shape == (n, 5)
    assert np.all(exp.touched[exp.distance < -1e-4])
    free = exp.free(0.015)
    assert np.all(exp.distance[free] >= 0.015) and not np.any(exp.touched[free])


# ------------------------------------------------------------------ geometry
def test_triangulation_inverts_the_stereo_projection(arm):
    from cortexsim.robot.free_space import stereo_projection, triangulate
    pts = np.array([[0.45, -0.2, 0.35], [0.3, 0.25, 0.5], [0.55, 0.0, 0.3]])
    for p, px in zip(pts, stereo_projection(arm, pts)):
        np.testing.assert_allclose(triangulate(arm, px), p, atol=1e-9)


def test_segment_box_test_against_known_cases(arm):
    from cortexsim.robot.path_planning import segment_crosses_box
    m, d, g = arm.model, arm.data, arm.contacts.obstacle
    c, half = d.geom_xpos[g], m.geom_size[g]
    assert segment_crosses_box(m, d, g, c + [0, -0.3, 0], c + [0, 0.3, 0])
    assert not segment_crosses_box(m, d, g, c + [0, -0.3, half[2] + 0.01], c + [0, 0.3, half[2] + 0.01])
    assert segment_crosses_box(m, d, g, c + [0, -0.3, half[2] + 0.01], c + [0, 0.3, half[2] + 0.01], inflate=0.02)
    assert not segment_crosses_box(m, d, g, c + [0, -0.3, 0], c + [0, -0.2, 0])     # stops short


def test_reference_path_is_no_shorter_than_the_straight_line(arm):
    from cortexsim.robot.free_space import JointGrid, reference_shortest_path
    grid = JointGrid(arm, np.array([[-0.6, 0.6], [0.7, 1.9], [0.0, 1.2]]), 0.1, arm.encoder_angles())
    qa, qb = np.array([-0.5, 1.5, 0.6]), np.array([0.5, 1.5, 0.6])    # either side of the block
    pa, pb = (grid.positions[grid.nearest(q)] for q in (qa, qb))
    free_ref = reference_shortest_path(grid, qa, pa, qb, pb)
    assert np.isfinite(free_ref) and free_ref > 1.1 * np.linalg.norm(pa - pb)
    # with nothing in the way (the same side) the path is close to the straight line
    qc = np.array([-0.3, 1.5, 0.6])
    pc = grid.positions[grid.nearest(qc)]
    near = reference_shortest_path(grid, qa, pa, qc, pc)
    assert np.linalg.norm(pa - pc) <= near <= 1.2 * np.linalg.norm(pa - pc)


# -------------------------------------------------------------------- preset
def test_obstacle_preset_loads_and_the_default_scene_has_no_obstacle():
    p = load_preset(OBSTACLE_PRESET)
    assert p["obstacle"]["geom"] == "obstacle" and p["scene"]["mjcf"].endswith("softarm_obstacle.xml")
    assert load_preset("softarm_3dof")["obstacle"]["geom"] == ""
    model = mujoco.MjModel.from_xml_path(load_preset("softarm_3dof")["scene"]["mjcf"])
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle") < 0


@pytest.mark.parametrize("field, value, words", [
    ("clearance", -0.01, "in [0, 0.2] metres"),
    ("clearance", "wide", "a number"),
    ("geom", 3, "a string"),
])
def test_bad_obstacle_values_name_the_field(tmp_path, field, value, words):
    import tomli_w
    import tomllib
    from cortexsim.catalog import SCENES_DIR
    raw = tomllib.loads((SCENES_DIR / f"{OBSTACLE_PRESET}.toml").read_text())
    raw["obstacle"][field] = value
    raw["scene"]["mjcf"] = str(SCENES_DIR / "softarm_obstacle.xml")
    path = tmp_path / "bad.toml"
    path.write_bytes(tomli_w.dumps(raw).encode())
    with pytest.raises(ConfigError) as err:
        load_preset(path)
    assert f"obstacle.{field}" in str(err.value) and words in str(err.value)


def test_a_missing_obstacle_geom_is_a_clear_error():
    from cortexsim.robot.obstacles import ObstacleContacts
    model = mujoco.MjModel.from_xml_path(load_preset(OBSTACLE_PRESET)["scene"]["mjcf"])
    with pytest.raises(ConfigError, match="obstacle.geom.*no geom named 'wall'"):
        ObstacleContacts(model, "wall")
    with pytest.raises(ConfigError, match="obstacle.geom.*names no obstacle"):
        ObstacleContacts(model, "")


def test_summary_counts_and_ratios():
    from cortexsim.robot.path_planning import summarize_pairs
    recs = [{"direct_collided": True, "planned_collided": False, "planned_final_px": 1.0, "direct_final_px": 30.0,
             "planned_path_mm": 300.0, "reference_path_mm": 250.0, "straight_mm": 200.0,
             "planned_final_mm": 3.0},
            {"direct_collided": True, "planned_collided": True, "planned_final_px": float("nan"),
             "direct_final_px": 10.0, "planned_path_mm": 200.0, "reference_path_mm": 200.0, "straight_mm": 100.0,
             "planned_final_mm": 5.0}]
    s = summarize_pairs(recs)
    assert (s["n_pairs"], s["collisions_direct"], s["collisions_planned"], s["n_final_unseen"]) == (2, 2, 1, 1)
    assert s["mean_final_px"] == 1.0 and s["mean_final_mm"] == 4.0 and s["path_length_ratio"] == pytest.approx((1.2 + 1.0) / 2)
    assert s["planned_to_straight_ratio"] == pytest.approx((1.5 + 2.0) / 2)
