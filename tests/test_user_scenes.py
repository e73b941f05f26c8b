"""A scene of one's own, as a new user writes it: a TOML file with two walls, loaded, checked, registered, refused."""

from __future__ import annotations

import copy
import re
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import ghgg
from ghgg import cli
from ghgg.core.graph import GRAPH_MARGIN, ObstacleGraph
from ghgg.envs.checks import check_scene, describe_scene, load_scene
from ghgg.envs.scenes import (
    REACH_TOLERANCE,
    SCENES,
    Box,
    GoalDistribution,
    GripperWeld,
    SceneError,
    gripper_reach,
    shoulder_distance,
)
from ghgg.envs.sim import registration

# Two walls across a pushing table: the block starts behind the first, the goals lie beyond the second.
TWO_WALLS = {
    "name": "TwoWalls",
    "gripper": "blocked",
    "max_episode_steps": 80,
    "gripper_start": [1.30, 0.95, 0.43],
    "tables": [{"center": [1.3, 0.75, 0.2], "half_size": [0.25, 0.35, 0.2]}],
    "obstacles": [{"center": [1.20, 0.80, 0.45], "half_size": [0.15, 0.02, 0.05]},   # y 0.78 .. 0.82
                  {"center": [1.40, 0.65, 0.45], "half_size": [0.15, 0.02, 0.05]}],  # y 0.63 .. 0.67
    "field": {"center": [1.3, 0.75, 0.5], "half_size": [0.25, 0.35, 0.1]},
    "object_start": {"center": [1.3, 0.95, 0.425], "half_size": [0.06, 0.06, 0.0]},
    "goal": {"box": {"center": [1.3, 0.50, 0.425], "half_size": [0.1, 0.06, 0.0]}},
}


def _toml(value) -> str:
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def write_scene(path, raw=None, **changes):
    """Write TWO_WALLS (or `raw`) with top-level `changes` as a TOML file; return its path as a string."""
    raw = copy.deepcopy(TWO_WALLS if raw is None else raw)
    raw.update(changes)
    path.write_text("".join(f"{key} = {_toml(value)}\n" for key, value in raw.items()))
    return str(path)


def with_start(y_low: float, y_high: float, x=(1.15, 1.27)) -> dict:
    return {"center": [sum(x) / 2, (y_low + y_high) / 2, 0.425], "half_size": [(x[1] - x[0]) / 2,
                                                                                (y_high - y_low) / 2, 0.0]}


def one_line_error(path: str, match: str) -> str:
    """The SceneError loading `path` raises: one line, starting with the file's path, matching."""
    with pytest.raises(SceneError) as caught:
        load_scene(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{path}: ") and "np.float64" not in message, message
    assert re.search(match, message), message
    return message


@pytest.fixture
def gym_ids():
    """Ids that a test registers, removed again afterwards (the registry is global to the process)."""
    ids = []
    yield ids
    for gym_id in ids:
        gym.registry.pop(gym_id, None)
        registration._SOURCES.pop(gym_id, None)


def test_the_two_wall_file_loads_and_the_graph_joins_start_and_goal(tmp_path):
    scene = load_scene(write_scene(tmp_path / "two_walls.toml"))
    assert scene.name == "TwoWalls" and len(scene.obstacles) == 2 and scene.max_episode_steps == 80
    check = check_scene(scene)
    assert check.shape == check.default_shape == (31, 31, 11) and not check.density and not check.notes
    assert check.n_lattice == 31 * 31 * 11 and 0 < check.n_free < check.n_lattice
    # The block goes round the walls: the graph distance is longer than the straight 0.45 m.
    assert check.euclidean_distance == pytest.approx(0.45)
    assert check.graph_distance > check.euclidean_distance + 0.05
    assert check.raised_obstacles == (0, 1)  # 10 cm walls under a field up to 0.60: a pushed block cannot climb


# ------------------------------------------------------------------------------- a pushed block and low walls

def low_wall(x_low: float, x_high: float, y: float) -> dict:
    """A wall 4 cm thick and 10 cm high (z 0.40 .. 0.50) across x_low .. x_high: under the field's top (0.60)."""
    return {"center": [(x_low + x_high) / 2, y, 0.45], "half_size": [(x_high - x_low) / 2, 0.02, 0.05]}


# A slalom: the first wall leaves a 12 cm gap at the +x end of the table, the second one at the -x end.
SLALOM = [low_wall(1.05, 1.43, 0.82), low_wall(1.17, 1.55, 0.66)]


def test_a_pushed_blocks_graph_goes_round_walls_lower_than_the_field_not_over_them(tmp_path, capsys):
    scene = load_scene(write_scene(tmp_path / "slalom.toml", obstacles=SLALOM))
    check = check_scene(scene)
    graph = ObstacleGraph(scene)
    start, goal = np.asarray(scene.object_start.center), np.asarray(scene.goal.region().center)
    path = graph.shortest_path(start, goal)
    for wall in scene.obstacles:  # not a vertex of the path above a wall, grown by the margin
        over = np.all(np.abs(path[:, :2] - wall.center[:2]) <= np.asarray(wall.half_size[:2]) + GRAPH_MARGIN, axis=1)
        assert not over.any(), path[over]
    # Round both ends: start -> (1.49, 0.82) -> (1.11, 0.66) -> goal is 0.93 m, against 0.45 m straight; the path
    # over both walls was 0.57 m.
    assert check.raised_obstacles == (0, 1) and 0.9 < check.graph_distance < 1.05
    assert float(ObstacleGraph(scene, slides=False).distance(start, goal[None])[0]) < 0.6
    # A free gripper lifts the block over the walls: its graph keeps them as they are.
    lifted = check_scene(load_scene(write_scene(tmp_path / "lifted.toml", obstacles=SLALOM, gripper="free")))
    assert lifted.raised_obstacles == () and lifted.graph_distance < 0.6
    assert cli.main(["scenes", str(tmp_path / "slalom.toml")]) == 0
    out = capsys.readouterr().out
    assert ("pushed block: obstacles[0], obstacles[1] raised to the field's top (z = 0.6), so that paths go round "
            "them, not over them") in out and "\nok\n" in out


def test_a_low_wall_across_the_whole_table_walls_a_pushed_block_off(tmp_path, capsys):
    path = write_scene(tmp_path / "closed.toml", obstacles=[low_wall(1.05, 1.55, 0.82), SLALOM[1]])
    message = one_line_error(path, r"goal: no path through the obstacle graph .*the gripper is blocked: the block is "
                                   r"pushed along the table, round the obstacles, never over them\)")
    assert message.endswith('passage wider than 0.063 m between them at table height, or move goal / object_start, '
                            'or set gripper = "free" to lift the block')
    assert cli.main(["scenes", path]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ghgg scenes: error: {path}: goal: no path") and err.count("\n") == 1
    # Lifted, the block goes over the 10 cm wall: the same walls load with a free gripper.
    load_scene(write_scene(tmp_path / "free.toml", obstacles=[low_wall(1.05, 1.55, 0.82), SLALOM[1]], gripper="free"))


# ------------------------------------------------------------------------------------- object start and walls

def test_an_object_start_partly_inside_a_wall_is_refused_with_the_wall_and_the_bad_starts(tmp_path):
    # Starts y in 0.80 .. 0.92: cube centres below 0.845 put the cube (half-size 0.025) into wall 0 (y <= 0.82).
    path = write_scene(tmp_path / "s.toml", object_start={"center": [1.3, 0.86, 0.425],
                                                          "half_size": [0.06, 0.06, 0.0]})
    message = one_line_error(path, r"object_start: .*obstacles\[0\]")
    assert "cube centres in [(1.24, 0.8, 0.425) .. (1.36, 0.845, 0.425)]" in message
    assert "half-size 0.025 m" in message and "[(1.05, 0.78, 0.4) .. (1.35, 0.82, 0.5)]" in message
    assert "0.045 m towards +y" in message  # 0.82 - (0.80 - 0.025)


def test_the_cube_half_size_decides_and_a_start_that_touches_a_wall_stays_put(tmp_path):
    edge = 0.82 + 0.025  # wall 0's face plus the cube's half-size
    gripper = [1.45, 1.0, 0.50]  # out of the way of the block
    one_line_error(write_scene(tmp_path / "in.toml", gripper_start=gripper,
                               object_start=with_start(edge - 0.001, 0.905)),
                   r"object_start: .*obstacles\[0\].*0\.001 m towards \+y")
    scene = load_scene(write_scene(tmp_path / "ok.toml", gripper_start=gripper,
                                   object_start=with_start(edge, 0.905)))
    from ghgg.envs.sim.batch import FetchBatch

    batch = FetchBatch(scene, 20, nthread=1)
    before = batch.reset(seed=0)["achieved_goal"].copy()
    after = batch.step(np.zeros((20, 4))).observation["achieved_goal"]
    assert np.all(before[:, 1] >= edge - 1e-9)
    # The start inside the wall moved 12 cm in one zero-action step; a cube touching the wall stays.
    np.testing.assert_allclose(after, before, atol=1e-3)
    batch.close()


@pytest.mark.parametrize("name", sorted(SCENES))
def test_no_built_in_scene_starts_a_cube_or_draws_a_goal_inside_a_box(name):
    # Brute force, independent of the validation code: sampled starts and goals against every static box.
    scene = SCENES[name]
    rng = np.random.default_rng(0)
    starts = scene.sample_object_starts(rng, 4000)
    goals = scene.goal.sample(rng, 4000)
    h = scene.object_half_size
    for box in scene.tables + scene.obstacles:
        cube_overlap = np.all((starts - h < box.high - 1e-6) & (starts + h > box.low + 1e-6), axis=1)
        assert not cube_overlap.any(), (box, starts[cube_overlap][:3])
        assert not np.any(np.all((goals > box.low + 1e-6) & (goals < box.high - 1e-6), axis=1)), box


# ---------------------------------------------------------------------------------------------- goal and walls

@pytest.mark.parametrize("z", [0.425, 0.40])  # the cube's resting centre, and the paper's table-top goals
def test_a_goal_region_partly_inside_a_wall_is_refused(tmp_path, z):
    goal = {"box": {"center": [1.3, 0.60, z], "half_size": [0.1, 0.06, 0.0]}}  # y 0.54 .. 0.66; wall 1 from 0.63
    message = one_line_error(write_scene(tmp_path / "g.toml", goal=goal), r"goal\.box: .*obstacles\[1\]")
    assert f"goals in [(1.25, 0.63, {z:g}) .. (1.4, 0.66, {z:g})]" in message and "0.03 m towards -y" in message


def test_goals_touching_a_wall_or_on_top_of_one_are_accepted_and_points_inside_are_refused(tmp_path):
    beside = {"box": {"center": [1.3, 0.57, 0.425], "half_size": [0.1, 0.06, 0.0]}}  # y up to 0.63: the face
    assert load_scene(write_scene(tmp_path / "beside.toml", goal=beside)).goal.box.high[1] == pytest.approx(0.63)
    on_top = {"box": {"center": [1.4, 0.65, 0.50], "half_size": [0.05, 0.02, 0.0]}}  # wall 1's top face
    load_scene(write_scene(tmp_path / "top.toml", goal=on_top, gripper="free"))
    # A pushed block cannot be lifted onto the wall.
    message = one_line_error(write_scene(tmp_path / "pushed_top.toml", goal=on_top),
                             r"goal\.box: goals in \[\(1\.35, 0\.63, 0\.5\) \.\. \(1\.45, 0\.67, 0\.5\)\] "
                             r"lie on top of obstacles\[1\] .*cannot climb")
    assert message.endswith('Move goal.box off the obstacle\'s top, or set gripper = "free" so that the block can be '
                            'lifted')
    points = {"points": [[1.3, 0.5, 0.425], [1.45, 0.65, 0.40]]}  # the second at the foot of wall 1, inside it
    message = one_line_error(write_scene(tmp_path / "p.toml", goal=points), r"goal\.points\[1\]: .*obstacles\[1\]")
    assert "(1.45, 0.65, 0.4)" in message


def test_a_walled_off_goal_region_is_refused_and_a_narrow_passage_asks_for_a_finer_lattice(tmp_path):
    def wall(x_low, x_high):  # across the field at y = 0.75, as high as the field
        return {"center": [(x_low + x_high) / 2, 0.75, 0.5], "half_size": [(x_high - x_low) / 2, 0.02, 0.1]}

    message = one_line_error(write_scene(tmp_path / "closed.toml", obstacles=[wall(1.05, 1.55)]),
                             r"goal: no path through the obstacle graph .*31x31x11 and 61x61x21")
    assert "passage wider than 0.063 m" in message  # 2 x 0.02 margin + the 0.0233 m lattice spacing
    # A 5.2 cm gap centred between two x lines of the default lattice (spacing 1/60 m): after the 2 cm margins
    # its free strip (1.2 cm) holds no default lattice point but one of the twice finer lattice.
    centre = 1.05 + 15.5 / 60
    narrow = write_scene(tmp_path / "narrow.toml", obstacles=[wall(1.05, centre - 0.026), wall(centre + 0.026, 1.55)])
    check = check_scene(load_scene(narrow))
    assert check.shape == (61, 61, 21) and "curriculum.graph_shape=61x61x21" in check.notes[0]
    wide = write_scene(tmp_path / "wide.toml", obstacles=[wall(1.05, 1.25), wall(1.35, 1.55)])
    assert check_scene(load_scene(wide)).shape == (31, 31, 11)


def test_an_obstacle_too_thin_for_the_default_lattice_is_reported_with_the_lattice_it_needs(tmp_path):
    thin = {"center": [1.20, 0.75, 0.45], "half_size": [0.15, 0.005, 0.05]}  # 1 cm, the lattice steps 2.3 cm
    check = check_scene(load_scene(write_scene(tmp_path / "thin.toml", obstacles=[thin])))
    assert check.density and "obstacles[0]" in check.density[0]
    assert check.shape == (31, 72, 11) and "curriculum.graph_shape=31x72x11" in check.notes[0]


def test_too_thin_walls_get_the_same_one_line_from_ghgg_scenes_and_from_ghgg_train(tmp_path, capsys):
    walls = [{"center": [1.20, 0.80, 0.45], "half_size": [0.15, 0.005, 0.05]},
             {"center": [1.40, 0.65, 0.45], "half_size": [0.15, 0.004, 0.05]}]
    path = write_scene(tmp_path / "thin.toml", obstacles=walls)
    note = ("the lattice 31x31x11 is too coarse for the obstacles: on y, obstacles[0], obstacles[1] (half-sizes down "
            "to 0.004 m) not above half the lattice spacing (0.01167 m), so they could fall between two lattice "
            "points; G-HGG needs curriculum.graph_shape=31x89x11 or finer (or graph_shape = [31, 89, 11] in the "
            "scene)")
    assert check_scene(load_scene(path)).notes == (note,)
    assert cli.main(["scenes", path]) == 0 and f"note: {note}\n" in capsys.readouterr().out
    assert cli.main(["train", "--scene", path, "--method", "ghgg", "--iterations", "1",
                     "--run-dir", str(tmp_path / "run")]) == 2
    assert capsys.readouterr().err == f"ghgg train: error: scene 'TwoWalls': {note}\n"
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("name", sorted(SCENES))
def test_every_built_in_scene_passes_the_check(name):
    check = check_scene(SCENES[name])
    assert check.shape == check.default_shape and not check.density


def test_the_labyrinth_detour_and_the_open_table_straight_line():
    labyrinth = check_scene(SCENES["FetchPushLabyrinth"])
    assert labyrinth.graph_distance > 2 * labyrinth.euclidean_distance  # out of the pocket, round the walls
    open_table = check_scene(SCENES["FetchPickNoObstacle"])
    # No obstacle: the lattice path is at most 12.8 % longer than the straight line (see test_graph.py).
    assert open_table.euclidean_distance <= open_table.graph_distance * 1.001
    assert open_table.graph_distance <= 1.13 * open_table.euclidean_distance


# ----------------------------------------------------------------------------------------------------- reach

def test_gripper_and_object_starts_out_of_the_arms_reach_are_refused(tmp_path):
    one_line_error(write_scene(tmp_path / "high.toml", gripper_start=[1.30, 0.75, 1.40]),
                   r"gripper_start: .*beyond the arm's reach of 0\.000 m at z = 1\.4; .*no higher than 1\.344 m")
    one_line_error(write_scene(tmp_path / "far.toml", gripper_start=[1.80, 0.75, 0.46]),
                   r"gripper_start: \(1\.8, 0\.75, 0\.46\) lies 1\.076 m .* reach of 1\.028 m")
    # A start on a second table 1.1 m out: at z = 0.425 the grip reaches 1.016 m, a cube's centre 0.025 m farther.
    far_table = {"center": [1.75, 0.75, 0.2], "half_size": [0.2, 0.35, 0.2]}
    one_line_error(write_scene(tmp_path / "o.toml", tables=TWO_WALLS["tables"] + [far_table],
                               object_start=with_start(0.70, 0.80, x=(1.76, 1.84))),
                   r"object_start: its corner \(1\.84, 0\.8, 0\.425\) lies 1\.117 m .* beyond the 1\.041 m")


@pytest.mark.parametrize("weld", list(GripperWeld))
def test_the_reach_table_matches_the_simulated_arm(weld):
    # Drive the grip site outwards, far beyond its reach, at three heights and two directions: it stops where
    # the weld's table says (within the tolerance the directions differ by). With the mujoco2 weld the highest
    # target leaves the grip at the table's top row (0.967 m), or lower to the side.
    targets = np.array([(0.7245 + 1.5 * np.cos(a), 0.7441 + 1.5 * np.sin(a), z)
                        for a in (0.0, 0.8) for z in (0.45, 0.75, 1.1)])
    scene = SCENES["FetchPickAndPlace"].replace(name="Reach", object_min_gripper_distance=0.0,
                                                object_start=Box((1.10, 0.45, 0.425), (0.0, 0.0, 0.0)),
                                                goal=GoalDistribution(points=((1.3, 0.75, 0.5),)), gripper_weld=weld)
    from ghgg.envs.sim.batch import FetchBatch

    batch = FetchBatch(scene, len(targets), nthread=1)
    grip = batch.reset(seed=0)["observation"][:, :3]
    for _ in range(150):
        actions = np.zeros((len(targets), 4))
        actions[:, :3] = np.clip((targets - grip) / scene.action_scale, -1, 1)
        grip = batch.step(actions).observation["observation"][:, :3]
    batch.close()
    reach = np.array([gripper_reach(z, weld) for z in grip[:, 2]])
    assert np.all(shoulder_distance(grip) >= reach - 0.005), (shoulder_distance(grip), reach)
    assert np.all(shoulder_distance(grip) <= reach + REACH_TOLERANCE), (shoulder_distance(grip), reach)


def test_a_start_the_tipping_gripper_reaches_is_refused_with_the_mujoco2_weld(tmp_path):
    # A second table out to x = 1.95 and a field over both. Under this MuJoCo's weld the gripper tips and reaches
    # 1.03 m at z = 0.46; under MuJoCo 2.x's it stays upright and reaches 0.82 m.
    far_table = {"center": [1.75, 0.75, 0.2], "half_size": [0.2, 0.35, 0.2]}
    both = {"tables": TWO_WALLS["tables"] + [far_table],
            "field": {"center": [1.5, 0.75, 0.5], "half_size": [0.45, 0.35, 0.1]}}
    far_gripper = {"gripper_start": [1.70, 0.75, 0.46], **both}  # 0.976 m from the shoulder
    far_object = {"object_start": with_start(0.70, 0.80, x=(1.56, 1.62)), **both}  # corner 0.897 m out
    assert load_scene(write_scene(tmp_path / "g3.toml", **far_gripper)).gripper_start == (1.70, 0.75, 0.46)
    assert load_scene(write_scene(tmp_path / "o3.toml", **far_object)).object_start.high[0] == pytest.approx(1.62)
    one_line_error(write_scene(tmp_path / "g2.toml", gripper_weld="mujoco2", **far_gripper),
                   r"gripper_start: \(1\.7, 0\.75, 0\.46\) lies 0\.976 m .* beyond the arm's reach of 0\.824 m at "
                   r"z = 0\.46 with the mujoco2 gripper weld; move it closer .* no higher than 0\.967 m\)$")
    one_line_error(write_scene(tmp_path / "o2.toml", gripper_weld="mujoco2", **far_object),
                   r"object_start: its corner \(1\.62, 0\.8, 0\.425\) lies 0\.897 m .* beyond the 0\.847 m at which "
                   r"the gripper still touches a cube with the mujoco2 gripper weld; move or shrink")


def test_fetch_pick_and_throw_bins_within_reach_depend_on_the_weld():
    # The tipping gripper reaches over the near row of bins; the upright one (MuJoCo 2.x) reaches none of them.
    notes = {weld: check_scene(SCENES["FetchPickAndThrow"].replace(gripper_weld=weld)).notes for weld in GripperWeld}
    assert len(notes[GripperWeld.MUJOCO3]) == 1 and "with the" not in notes[GripperWeld.MUJOCO3][0]
    assert notes[GripperWeld.MUJOCO3][0].endswith("beyond the arm's reach of 1.012 m at its height (plus the 0.06 m "
                                                  "success threshold): the block gets there only pushed or thrown; "
                                                  "4 of the 8 goal points lie beyond reach")
    assert notes[GripperWeld.MUJOCO2] == (
        "the goal (1.8125, 1.0125, 0.4) lies 1.121 m from the shoulder axis, beyond the arm's reach of 0.821 m at its "
        "height with the mujoco2 gripper weld (plus the 0.06 m success threshold): the block gets there only pushed "
        "or thrown; 8 of the 8 goal points lie beyond reach",)


# ----------------------------------------------------------------------------------------------- Gymnasium id

def test_register_scene_gives_an_id_with_the_scenes_own_episode_length(tmp_path, gym_ids):
    path = write_scene(tmp_path / "two_walls.toml")
    gym_id = ghgg.register_scene(path)
    gym_ids.append(gym_id)
    assert gym_id == "ghgg/TwoWalls-v0"
    env = gym.make(gym_id)
    assert env.spec.max_episode_steps == 80 and env.unwrapped.scene == load_scene(path)
    env.reset(seed=0)
    truncated = [env.step(np.zeros(4, np.float32))[3] for _ in range(80)]
    assert truncated == [False] * 79 + [True]
    env.close()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "overriding environment" warning
        write_scene(tmp_path / "two_walls.toml", max_episode_steps=60)  # the file edited, then registered again
        assert ghgg.register_scene(path) == gym_id and gym.spec(gym_id).max_episode_steps == 60


def test_register_scene_refuses_a_taken_name(tmp_path, gym_ids):
    gym_ids.append(ghgg.register_scene(write_scene(tmp_path / "a.toml")))
    other = write_scene(tmp_path / "b.toml")
    with pytest.raises(SceneError, match=rf"^{other}: name: ghgg/TwoWalls-v0 is already registered from .*a\.toml"):
        ghgg.register_scene(other)
    built_in_name = write_scene(tmp_path / "c.toml", name="FetchPush")
    with pytest.raises(SceneError, match=r"c\.toml: name: 'FetchPush' is a built-in scene's"):
        ghgg.register_scene(built_in_name)
    assert ghgg.register_scene("FetchPush") == "ghgg/FetchPush-v0"
    scene = SCENES["FetchPush"].replace(name="MyPush", max_episode_steps=30)
    gym_ids.append(ghgg.register_scene(scene))
    assert gym.spec("ghgg/MyPush-v0").max_episode_steps == 30


def test_import_ghgg_stays_cheap():
    code = ("import sys, ghgg; assert callable(ghgg.register_scene); "
            "print(sorted({'mujoco', 'scipy'} & set(sys.modules)))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and run.stdout.strip() == "[]", run.stderr


# ---------------------------------------------------------------------------------------------- ghgg scenes

def test_ghgg_scenes_describes_a_file_and_reports_a_bad_one_in_one_line(tmp_path, capsys):
    path = write_scene(tmp_path / "two_walls.toml")
    assert cli.main(["scenes", path]) == 0
    out = capsys.readouterr().out
    for expected in ("scene TwoWalls: gripper blocked, 80 steps", "obstacles[1]   centre (1.4, 0.65, 0.45)",
                     "graph: lattice 31x31x11", "density: fine", "every goal is joined to every object start",
                     "object start centre -> goal region centre: graph 0.", "reach (", "\nok\n"):
        assert expected in out, (expected, out)
    bad = write_scene(tmp_path / "bad.toml",
                      object_start={"center": [1.3, 0.86, 0.425], "half_size": [0.06, 0.06, 0]})
    assert cli.main(["scenes", bad]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ghgg scenes: error: {bad}: object_start:") and err.count("\n") == 1
    assert cli.main(["scenes"]) == 0 and "FetchPushLabyrinth" in capsys.readouterr().out


# ------------------------------------------------------------------------------------------- messages

def test_a_goal_outside_the_field_is_reported_in_plain_numbers(tmp_path):
    goal = {"box": {"center": [1.3, 0.50, 0.425], "half_size": [0.1, 0.91, 0.0]}}
    message = one_line_error(write_scene(tmp_path / "g.toml", goal=goal), "outside the field")
    assert "reaches (1.2, -0.41, 0.425)" in message and "[(1.05, 0.4, 0.4) .. (1.55, 1.1, 0.6)]" in message


@pytest.mark.parametrize("field, change", [
    ("goal.box", {"goal": {"box": {"center": [1.3, 0.5, 0.425], "half_size": [0.1, -0.06, 0.0]}}}),
    ("object_start", {"object_start": {"center": [1.3, 0.95, 0.425], "half_size": [0.06, 0.06, -0.01]}}),
])
def test_a_negative_half_size_where_zero_is_allowed_says_one_thing(tmp_path, field, change):
    message = one_line_error(write_scene(tmp_path / "n.toml", **change),
                             rf"{field}\.half_size: expected half-sizes >= 0")
    assert "positive" not in message and "> 0" not in message


def test_a_zero_half_size_of_an_obstacle_asks_for_a_positive_one(tmp_path):
    wall = {"center": [1.20, 0.80, 0.45], "half_size": [0.15, 0.0, 0.05]}
    message = one_line_error(write_scene(tmp_path / "z.toml", obstacles=[wall]),
                             r"obstacles\[0\]\.half_size: expected half-sizes > 0")
    assert ">= 0" not in message


def test_a_typo_inside_a_nested_table_names_the_file_and_the_key_meant(tmp_path):
    raw = copy.deepcopy(TWO_WALLS)
    raw["obstacles"][0]["halfsize"] = raw["obstacles"][0].pop("half_size")
    message = one_line_error(write_scene(tmp_path / "t.toml", raw), r"obstacles\[0\]: unknown key\(s\) \['halfsize'\]")
    assert "did you mean 'half_size'" in message


@pytest.mark.parametrize("change, match", [
    ({"object_start": {"center": 5, "half_size": [0.06, 0.06, 0.0]}},
     r"object_start\.center: expected 3 numbers \[x, y, z\], found 5"),
    ({"object_start": {"center": "abc", "half_size": [0.06, 0.06, 0.0]}},
     r"object_start\.center: expected 3 numbers \[x, y, z\], found 'abc'"),
    ({"field": {"center": [1.3, 0.75, 0.5], "half_size": [0.25, 0.35]}},
     r"field\.half_size: expected 3 numbers \[hx, hy, hz\]"),
    ({"tables": 5},
     r"tables: expected an array of boxes \[\{ center = \[x, y, z\], half_size = \[hx, hy, hz\] \}, \.\.\.\], found 5"),
    ({"tables": [5]}, r"tables\[0\]: expected a table \{ center = "),
    ({"goal": {"points": 5}}, r"goal\.points: expected an array of points \[\[x, y, z\], \.\.\.\], found 5"),
    ({"goal": {"points": [5]}}, r"goal\.points\[0\]: expected 3 numbers \[x, y, z\], found 5"),
    ({"goal": 5}, r"goal: expected a table with `box`"),
    ({"goal": {"box": {"center": [1.3, 0.5, 0.425], "half_size": [0.1, 0.06, 0]}, "air_probability": "x"}},
     r"goal\.air_probability: expected a number in \[0, 1\], found 'x'"),
    ({"gripper_start": 5}, r"gripper_start: expected 3 numbers \[x, y, z\], found 5"),
    ({"gripper": 3}, r"gripper: expected one of \['free', 'blocked'\], found 3"),
    ({"gripper": [3]}, r"gripper: expected one of \['free', 'blocked'\], found \[3\]"),
    ({"name": 5}, r"name: expected a non-empty string, found 5"),
    ({"distance_threshold": "x"}, r"distance_threshold: expected a number > 0, found 'x'"),
    ({"timestep": True}, r"timestep: expected a number > 0, found True"),
    ({"max_episode_steps": 2.5}, r"max_episode_steps: expected an integer >= 1, found 2\.5"),
    ({"object_min_gripper_distance": "x"}, r"object_min_gripper_distance: expected a number >= 0, found 'x'"),
    # Values that passed `ghgg scenes` and then hung or failed in `ghgg train`:
    ({"object_min_gripper_distance": 10.0}, r"object_min_gripper_distance: 10 m: only 0\.0% of object_start .* "
                                            r"Use at most 0\.079 m, or move object_start away from the gripper$"),
    ({"object_mass": 1e-12}, r"object_mass: 1e-12 kg is too light for MuJoCo's compiler"),
    ({"n_substeps": 1000000000}, r"n_substeps: expected an integer from 1 to 1000, found 1000000000$"),
])
def test_a_malformed_field_gives_one_line_naming_it_and_the_expected_form(tmp_path, change, match):
    one_line_error(write_scene(tmp_path / "m.toml", **change), match)


def test_the_documented_example_loads(tmp_path):
    import ghgg.envs.scenes

    doc = ghgg.envs.scenes.__doc__
    example = doc[doc.index('    name = "MyScene"'):doc.index("\n\n", doc.index('    name = "MyScene"'))]
    path = tmp_path / "example.toml"
    path.write_text("\n".join(line[4:] for line in example.splitlines()))  # its comments are TOML comments
    scene = load_scene(path)
    assert scene.name == "MyScene" and check_scene(scene).shape == (31, 31, 11)


def test_a_goal_centre_off_the_graph_is_described_in_words_not_as_9999_metres(tmp_path):
    # A flat goal box on the wall's top (a free gripper lifts the block there): its centre's lattice point lies
    # inside the wall grown by the margin, where G-HGG's metric gives the authors' 9999.
    on_top = {"box": {"center": [1.4, 0.65, 0.50], "half_size": [0.05, 0.02, 0.0]}}
    scene = load_scene(write_scene(tmp_path / "top.toml", goal=on_top, gripper="free"))
    check = check_scene(scene)
    assert check.graph_distance == 9999.0
    text = describe_scene(scene)
    assert ("object start centre -> goal region centre: no graph distance: the goal region centre lies inside "
            "obstacles[1] grown by 0.02 m (G-HGG's metric gives it 9999) (straight ") in text
    assert "9999.000" not in text


@pytest.mark.parametrize("half_height, air, words", [
    (0.0, 1.0, None),
    (0.1, 1.0, ", z uniform over the box"),
    (0.1, 0.5, ", z uniform over the box with probability 0.5, else at its lowest z"),
    (0.1, 0.0, ", always at the box's lowest z"),
])
def test_the_goal_boxs_air_probability_is_described_only_where_the_box_has_height(tmp_path, half_height, air, words):
    goal = {"box": {"center": [1.3, 0.50, 0.425 + half_height], "half_size": [0.1, 0.06, half_height]},
            "air_probability": air}
    field = {"center": [1.3, 0.75, 0.6], "half_size": [0.25, 0.35, 0.2]}
    scene = load_scene(write_scene(tmp_path / "g.toml", goal=goal, field=field, gripper="free"))
    line = next(line for line in describe_scene(scene).splitlines() if line.startswith("  goal "))
    assert "probability 1" not in line and "in the air" not in line
    assert line.endswith(words if words else "half-size (0.1, 0.06, 0)"), line
