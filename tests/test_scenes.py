import json

import numpy as np
import pytest

from ghgg.envs.checks import describe_scene, load_scene
from ghgg.envs.scenes import (
    PAPER_SCENES,
    PHYSICS_FIELDS,
    SCENES,
    Box,
    GoalDistribution,
    GripperWeld,
    SceneError,
    ScenePhysics,
    scene_from_dict,
    scene_to_dict,
)
from ghgg.runs.rundir import load_run_config

LABYRINTH = SCENES["FetchPushLabyrinth"]


def test_paper_scenes_are_built_in_with_the_papers_numbers():
    assert set(PAPER_SCENES) <= set(SCENES)
    assert LABYRINTH.max_episode_steps == 100 and LABYRINTH.gripper.value == "blocked"
    assert len(LABYRINTH.obstacles) == 3
    throw = SCENES["FetchPickAndThrow"]
    assert throw.distance_threshold == 0.06 and len(throw.obstacles) == 8 and len(throw.goal.points) == 8
    assert SCENES["FetchPush"].max_episode_steps == 50


@pytest.mark.parametrize("name", sorted(SCENES))
def test_dict_round_trip_gives_an_equal_scene(name):
    assert scene_from_dict(scene_to_dict(SCENES[name])) == SCENES[name]


def test_goal_samples_stay_in_the_goal_distribution():
    rng = np.random.default_rng(0)
    goals = LABYRINTH.goal.sample(rng, 1000)
    assert np.all(LABYRINTH.goal.box.contains(goals))
    assert goals[:, 0].std() > 0.02  # uniform over ±0.06, not the centre
    points = SCENES["FetchPickAndThrow"].goal.sample(rng, 500)
    assert {tuple(p) for p in points} == set(SCENES["FetchPickAndThrow"].goal.points)


def test_pick_and_place_puts_half_the_goals_on_the_table():
    goals = SCENES["FetchPickAndPlace"].goal.sample(np.random.default_rng(0), 4000)
    on_table = np.isclose(goals[:, 2], 0.425)
    assert 0.45 < on_table.mean() < 0.55


def test_compute_reward_is_sparse_and_broadcasts():
    achieved = np.zeros((4, 7, 3))
    desired = np.zeros((4, 7, 3))
    desired[..., 0] = 0.049
    desired[0, 0, 0] = 0.051
    reward = LABYRINTH.compute_reward(achieved, desired)
    assert reward.shape == (4, 7) and reward[0, 0] == -1 and np.all(reward.ravel()[1:] == 0)


def test_non_positive_box_size_names_the_field():
    bad = LABYRINTH.obstacles[:2] + (Box((1.33, 0.75, 0.5), (0.02, 0.0, 0.1)),)
    with pytest.raises(SceneError, match=r"obstacles\[2\]\.half_size"):
        LABYRINTH.replace(obstacles=bad)


def test_obstacle_covering_the_start_or_goal_region_is_refused():
    with pytest.raises(SceneError, match=r"^object_start: .* inside obstacles\[0\].*towards [+-][xy]"):
        LABYRINTH.replace(obstacles=(Box((1.20, 0.94, 0.45), (0.1, 0.1, 0.1)),))
    with pytest.raises(SceneError, match=r"^goal\.box: .* inside obstacles\[0\].*towards [+-][xy]"):
        LABYRINTH.replace(obstacles=(Box((1.20, 0.56, 0.45), (0.1, 0.1, 0.1)),))


def test_goal_distribution_outside_the_field_is_refused():
    with pytest.raises(SceneError, match="outside the field"):
        LABYRINTH.replace(goal=GoalDistribution(box=Box((1.20, 0.56, 0.40), (0.06, 0.5, 0.0))))


def test_unknown_keys_are_refused_with_the_allowed_ones(tmp_path):
    raw = scene_to_dict(LABYRINTH)
    raw["obstacle"] = raw.pop("obstacles")
    with pytest.raises(SceneError, match=r"unknown key\(s\) \['obstacle'\]"):
        scene_from_dict(raw)
    raw = scene_to_dict(LABYRINTH)
    raw["field"]["halfsize"] = [1, 1, 1]
    with pytest.raises(SceneError, match=r"field: unknown key\(s\) \['halfsize'\]"):
        scene_from_dict(raw)


WALL_TOML = """
name = "Wall"
gripper = "free"
gripper_start = [1.30, 0.95, 0.50]
tables = [{ center = [1.3, 0.75, 0.2], half_size = [0.25, 0.35, 0.2] }]
obstacles = [{ center = [1.3, 0.75, 0.475], half_size = [0.25, 0.04, 0.075] }]
field = { center = [1.3, 0.75, 0.6], half_size = [0.25, 0.35, 0.2] }
object_start = { center = [1.3, 0.95, 0.425], half_size = [0.06, 0.06, 0.0] }
[goal]
box = { center = [1.3, 0.55, 0.425], half_size = [0.2, 0.1, 0.0] }
"""


def test_toml_scene_loads(tmp_path):
    path = tmp_path / "wall.toml"
    path.write_text(WALL_TOML)
    scene = load_scene(path)
    assert scene.name == "Wall" and scene.obstacles[0].half_size == (0.25, 0.04, 0.075)


def test_unknown_scene_name_lists_the_built_in_ones(tmp_path):
    with pytest.raises(SceneError, match="FetchPushLabyrinth"):
        load_scene("FetchPushLabyrith")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(bad)


def test_the_scene_carries_its_g_hgg_settings_the_paper_values_for_the_built_in_scenes():
    for name, scene in SCENES.items():
        throw = name == "FetchPickAndThrow"
        assert scene.stop_fraction == (0.9 if throw else 0.3), name
        assert scene.graph_shape == ((51, 51, 7) if throw else (31, 31, 11)), name
        assert scene_from_dict(scene_to_dict(scene)) == scene
    # A renamed scene keeps them: they are the scene's, not its name's.
    renamed = SCENES["FetchPickAndThrow"].replace(name="MyBins")
    assert (renamed.stop_fraction, renamed.graph_shape) == (0.9, (51, 51, 7))


def test_stop_fraction_and_graph_shape_are_toml_keys_with_defaults_and_checks(tmp_path):
    path = tmp_path / "wall.toml"
    path.write_text(WALL_TOML)
    assert (load_scene(path).stop_fraction, load_scene(path).graph_shape) == (0.3, (31, 31, 11))
    path.write_text("stop_fraction = 0.6\ngraph_shape = [41, 41, 11]\n" + WALL_TOML)
    scene = load_scene(path)
    assert (scene.stop_fraction, scene.graph_shape) == (0.6, (41, 41, 11))
    _assert_refused(path, (("stop_fraction = 1.5", r"stop_fraction: expected a number in \[0, 1\]"),
                           ("graph_shape = [31, 31]", r"graph_shape: expected 3 integers \[n_x, n_y, n_z\]"),
                           ("graph_shape = [31, 1, 11]", r"graph_shape: expected 3 integers >= 2"),
                           ("graph_shape = [31, 31.5, 11]", r"graph_shape: expected 3 integers >= 2")))


def _assert_refused(path, lines_and_messages):
    """Each TOML line, put before WALL_TOML in `path`, makes load_scene fail with its message."""
    for line, message in lines_and_messages:
        path.write_text(line + "\n" + WALL_TOML)
        with pytest.raises(SceneError, match=f"{path.name}: {message}"):
            load_scene(path)


def test_gripper_weld_is_a_toml_key_this_mujocos_weld_by_default(tmp_path):
    path = tmp_path / "wall.toml"
    path.write_text(WALL_TOML)
    assert load_scene(path).physics.gripper_weld is GripperWeld.MUJOCO3
    path.write_text('gripper_weld = "mujoco2"\n' + WALL_TOML)
    scene = load_scene(path)
    assert scene.physics.gripper_weld is GripperWeld.MUJOCO2
    assert scene_from_dict(scene_to_dict(scene)) == scene
    assert "gripper weld mujoco2" in describe_scene(scene)
    path.write_text('gripper_weld = "mujoco1"\n' + WALL_TOML)
    with pytest.raises(SceneError, match=r"wall.toml: gripper_weld: expected one of \['mujoco3', 'mujoco2'\]"):
        load_scene(path)


@pytest.mark.parametrize("key, described", [("arm_joint_limits", "arm joints unlimited"),
                                             ("forward_after_step", "positions observed one substep old")])
def test_the_switches_for_the_authors_simulator_are_toml_keys_on_by_default(tmp_path, key, described):
    path = tmp_path / "wall.toml"
    path.write_text(WALL_TOML)
    assert getattr(load_scene(path).physics, key) is True
    assert described not in describe_scene(load_scene(path))
    path.write_text(f"{key} = false\n" + WALL_TOML)
    scene = load_scene(path)
    assert getattr(scene.physics, key) is False
    assert scene_from_dict(scene_to_dict(scene)) == scene
    assert described in describe_scene(scene)
    path.write_text(f'{key} = "no"\n' + WALL_TOML)
    with pytest.raises(SceneError, match=rf"wall.toml: {key}: expected true or false, found 'no'"):
        load_scene(path)


def test_finger_start_is_a_toml_key_left_as_the_setup_leaves_the_fingers_by_default(tmp_path):
    path = tmp_path / "wall.toml"
    path.write_text(WALL_TOML)
    closed = load_scene(path)
    assert closed.physics.finger_start is None
    assert "finger_start" not in scene_to_dict(closed)["physics"]
    assert scene_from_dict(scene_to_dict(closed)) == closed
    assert "fingers open" not in describe_scene(closed)
    path.write_text("finger_start = [0.0, 0.0271]\n" + WALL_TOML)
    scene = load_scene(path)
    assert scene.physics.finger_start == (0.0, 0.0271)
    assert scene_from_dict(scene_to_dict(scene)) == scene
    assert "fingers open (0, 0.0271) (right, left)" in describe_scene(scene)
    _assert_refused(path, (("finger_start = [0.0]", r"finger_start: expected 2 numbers \[right, left\]"),
                           ("finger_start = [0.0, 0.06]", r"finger_start: expected 2 numbers in \[0, 0.05\]"),
                           ("finger_start = [-0.01, 0.0]", r"finger_start: expected 2 numbers in \[0, 0.05\]"),
                           ('finger_start = [0.0, "open"]', r"finger_start: expected 2 numbers in \[0, 0.05\]")))


def test_a_scene_definition_from_an_older_run_directory_gets_the_settings_of_the_built_in_scene_of_its_name(
        tmp_path):
    """Before the Scene carried them, config.json's scene_definition had neither key (they came from the name)."""
    def old_run(name, scene):
        definition = {k: v for k, v in scene_to_dict(scene).items() if k not in ("stop_fraction", "graph_shape")}
        run_dir = tmp_path / name
        run_dir.mkdir()
        (run_dir / "config.json").write_text(json.dumps(
            {"ghgg_version": "0.1.0", "config": {"scene": scene.name}, "scene_definition": definition}))
        return load_run_config(run_dir)[1]

    throw = old_run("throw", SCENES["FetchPickAndThrow"].replace(max_episode_steps=10))
    assert (throw.stop_fraction, throw.graph_shape, throw.max_episode_steps) == (0.9, (51, 51, 7), 10)
    other = old_run("other", SCENES["FetchPickAndThrow"].replace(name="MyBins"))
    assert (other.stop_fraction, other.graph_shape) == (0.3, (31, 31, 11))  # no built-in of that name: defaults


# ------------------------------------------------------------------------------------- ranges and start sampling

def test_a_minimum_gripper_distance_no_start_satisfies_is_refused_with_the_largest_that_works():
    push = SCENES["FetchPush"]  # starts ±0.15 around the gripper's xy: its corners lie 0.212 m away
    with pytest.raises(SceneError, match=r"^object_min_gripper_distance: 10 m: only 0\.0% of object_start lies that "
                                         r"far .* at least 1% must\. Use at most 0\.198 m, or move object_start"):
        push.replace(object_min_gripper_distance=10.0)
    with pytest.raises(SceneError, match=r"only 0\.8% of object_start"):  # too rarely: ~125 draws per start
        push.replace(object_min_gripper_distance=0.2)
    starts = push.replace(object_min_gripper_distance=0.198).sample_object_starts(np.random.default_rng(0), 50)
    assert np.all(np.linalg.norm(starts[:, :2] - push.gripper_start[:2], axis=1) >= 0.198)


def test_redrawing_object_starts_is_bounded():
    # A scene changed behind validation's back (frozen dataclass): sampling stops with a message, not a hang.
    scene = SCENES["FetchPush"].replace(name="Unsatisfiable")
    object.__setattr__(scene, "object_min_gripper_distance", 10.0)
    with pytest.raises(SceneError, match=r"^object_min_gripper_distance: after 10000 redraws 3 of 3 object starts "
                                         r"still lay within 10 m"):
        scene.sample_object_starts(np.random.default_rng(0), 3)


# FetchPush's starts of seed 0 as the unbounded loop drew them; the first and third were redrawn (too close).
EXPECTED_PUSH_STARTS = [[1.4491212829762707, 0.6091756725916393, 0.42500000000000004],
                        [1.196858290658559, 0.8430810717600817, 0.42500000000000004],
                        [1.2445966861807678, 0.858053676704966, 0.42500000000000004],
                        [1.4724217271363305, 0.8438560662364596, 0.42500000000000004]]


def test_bounded_redrawing_draws_the_same_starts_as_before():
    # Seeded results stay bit for bit.
    starts = SCENES["FetchPush"].sample_object_starts(np.random.default_rng(0), 4)
    np.testing.assert_array_equal(starts, EXPECTED_PUSH_STARTS)


@pytest.mark.parametrize("change, match", [
    ({"object_mass": 1e-12}, r"^object_mass: 1e-12 kg is too light for MuJoCo's compiler, .* use more than "
                             r"2\.4e-12 kg"),
    ({"n_substeps": 10 ** 9}, r"^n_substeps: expected an integer from 1 to 1000, found 1000000000$"),
    ({"timestep": 0.5}, r"^timestep: expected at most 0\.01 s, found 0\.5$"),
    ({"action_scale": 2.0}, r"^action_scale: expected at most 0\.5 m per step, found 2\.0$"),
    ({"object_mass": float("inf")}, r"^object_mass: expected a number > 0, found inf$"),
])
def test_physics_fields_outside_what_mujoco_builds_and_steps_are_refused(change, match):
    with pytest.raises(SceneError, match=match):
        SCENES["FetchPush"].replace(**change)


# ---------------------------------------------------------------------------------------------- Scene.physics

def _flat(definition: dict) -> dict:
    """A scene definition as ghgg wrote it before the physics switches were grouped: their keys at the top level."""
    flat = {key: value for key, value in definition.items() if key != "physics"}
    return {**flat, **definition["physics"]}


def test_the_built_in_scenes_physics_switches_are_the_ones_they_had():
    physics = {name: scene.physics for name, scene in SCENES.items()}
    expected = {name: ScenePhysics() for name in SCENES}
    expected["FetchPickAndThrow"] = ScenePhysics(gripper_weld=GripperWeld.MUJOCO2)
    for name in ("FetchPickObstacle", "FetchPickNoObstacle"):
        expected[name] = ScenePhysics(finger_start=(0.0, 0.0271))
    assert physics == expected
    assert not any(hasattr(SCENES["FetchPush"], name) for name in PHYSICS_FIELDS)  # only under .physics now


def test_replace_takes_the_physics_switches_by_name_and_keeps_the_others():
    obstacle = SCENES["FetchPickObstacle"]
    welded = obstacle.replace(gripper_weld=GripperWeld.MUJOCO2, arm_joint_limits=False)
    assert welded.physics == ScenePhysics(GripperWeld.MUJOCO2, False, True, (0.0, 0.0271))
    assert obstacle.replace(physics=ScenePhysics()).physics.finger_start is None
    with pytest.raises(SceneError, match=r"^physics\.finger_start: expected 2 numbers in \[0, 0\.05\]"):
        obstacle.replace(finger_start=(0.0, 0.2))


@pytest.mark.parametrize("name", sorted(SCENES))
def test_scene_definitions_with_flat_physics_keys_still_read_and_are_written_nested(name, tmp_path):
    scene = SCENES[name]
    written = scene_to_dict(scene)
    assert not set(PHYSICS_FIELDS) & set(written) and set(written["physics"]) <= set(PHYSICS_FIELDS)
    assert scene_from_dict(_flat(written)) == scene == scene_from_dict(written)
    # An older run directory's config.json, whose scene_definition has the four keys flat.
    run_dir = tmp_path / "old_run"
    run_dir.mkdir()
    (run_dir / "config.json").write_text(json.dumps(
        {"ghgg_version": "0.1.0", "config": {"scene": name}, "scene_definition": _flat(written)}))
    assert load_run_config(run_dir)[1] == scene


def test_a_toml_physics_table_and_flat_keys_give_the_same_scene(tmp_path):
    flat, table = tmp_path / "flat.toml", tmp_path / "table.toml"
    flat.write_text('gripper_weld = "mujoco2"\nfinger_start = [0.0, 0.0271]\n' + WALL_TOML)
    table.write_text(WALL_TOML + '[physics]\ngripper_weld = "mujoco2"\nfinger_start = [0.0, 0.0271]\n')
    assert load_scene(flat) == load_scene(table)
    assert load_scene(table).physics == ScenePhysics(GripperWeld.MUJOCO2, finger_start=(0.0, 0.0271))
    # Errors name the key as the file wrote it.
    table.write_text(WALL_TOML + "[physics]\nfinger_start = [0.0, 0.06]\n")
    with pytest.raises(SceneError, match=r"table\.toml: physics\.finger_start: expected 2 numbers in \[0, 0\.05\]"):
        load_scene(table)
    table.write_text(WALL_TOML + "[physics]\nfingers_start = [0.0, 0.0]\n")
    with pytest.raises(SceneError, match=r"table\.toml: physics: unknown key\(s\) \['fingers_start'\] \(did you mean "
                                         r"'finger_start'"):
        load_scene(table)
    table.write_text("arm_joint_limits = false\n" + WALL_TOML + "[physics]\narm_joint_limits = false\n")
    with pytest.raises(SceneError, match=r"table\.toml: physics: arm_joint_limits given both in the \[physics\] "
                                         r"table and at the top level; keep the \[physics\] table only$"):
        load_scene(table)
