import numpy as np
import pytest

from ghgg.scenes import (
    PAPER_SCENES, SCENES, Box, GoalDistribution, SceneError, scene_from_dict, scene_to_dict,
)
from ghgg.scene_check import load_scene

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


def test_toml_scene_loads(tmp_path):
    path = tmp_path / "wall.toml"
    path.write_text("""
name = "Wall"
gripper = "free"
gripper_start = [1.30, 0.95, 0.50]
tables = [{ center = [1.3, 0.75, 0.2], half_size = [0.25, 0.35, 0.2] }]
obstacles = [{ center = [1.3, 0.75, 0.475], half_size = [0.25, 0.04, 0.075] }]
field = { center = [1.3, 0.75, 0.6], half_size = [0.25, 0.35, 0.2] }
object_start = { center = [1.3, 0.95, 0.425], half_size = [0.06, 0.06, 0.0] }
[goal]
box = { center = [1.3, 0.55, 0.425], half_size = [0.2, 0.1, 0.0] }
""")
    scene = load_scene(path)
    assert scene.name == "Wall" and scene.obstacles[0].half_size == (0.25, 0.04, 0.075)


def test_unknown_scene_name_lists_the_built_in_ones(tmp_path):
    with pytest.raises(SceneError, match="FetchPushLabyrinth"):
        load_scene("FetchPushLabyrith")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(bad)
