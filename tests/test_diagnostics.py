"""`ghgg diagnose`: what a run's stored episodes and goals show, on made-up episodes whose answers are known and on
a tiny real run."""

import dataclasses
import json

import numpy as np
import pytest

from ghgg.analysis import diagnostics
from ghgg.analysis.distances import load_distance
from ghgg.cli import main
from ghgg.core.agent import AgentConfig
from ghgg.core.curriculum import CurriculumConfig, GoalCurriculum, Method
from ghgg.core.replay import ReplayConfig
from ghgg.envs.scenes import SCENES
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig

REST = 0.425  # the block's centre resting on the table


def chunk(blocks, success, grips=None, goals=None):
    """A replay chunk from block paths [episodes, T+1, 3] (grip site at `grips`, default 0.1 m above the block)."""
    block = np.asarray(blocks, np.float32)
    grip = block + np.float32([0, 0, 0.1]) if grips is None else np.asarray(grips, np.float32)
    obs = np.zeros(block.shape[:2] + (25,), np.float32)
    obs[..., 0:3] = grip
    goal = block[:, -1] if goals is None else np.asarray(goals, np.float32)
    desired = np.repeat(goal[:, None], block.shape[1] - 1, axis=1)
    return {"obs": obs, "achieved_goal": block, "desired_goal": desired,
            "action": np.zeros(desired.shape[:2] + (4,), np.float32), "success": np.asarray(success, bool)}


def store(run_dir, iteration, episodes):
    (run_dir / "replay").mkdir(exist_ok=True)
    np.savez(run_dir / "replay" / f"{iteration:06d}.npz", **episodes)


def path(*points):
    return [(x, y, z) for x, y, z in points]


# Four Labyrinth episodes: by the corridor into the goal pocket (success); through the middle wall into it; lifted
# over the walls and back to where it started; pushed off the table.
LABYRINTH_EPISODES = chunk([
    path((1.2, 0.9, REST), (1.4, 0.9, REST), (1.4, 0.6, REST), (1.2, 0.6, REST), (1.2, 0.6, REST)),
    path((1.2, 0.9, REST), (1.2, 0.8, REST), (1.2, 0.75, REST), (1.2, 0.65, REST), (1.2, 0.6, REST)),
    path((1.2, 0.9, REST), (1.2, 0.9, 0.55), (1.2, 0.9, 0.7), (1.2, 0.9, 0.5), (1.2, 0.9, REST)),
    path((1.2, 0.9, REST), (1.2, 1.0, REST), (1.2, 1.1, REST), (1.2, 1.15, 0.3), (1.2, 1.15, 0.1)),
], success=[True, False, False, False])


def test_block_paths_tell_the_corridor_from_the_wall_and_a_hop_from_a_fall(fake_run, tmp_path):
    run = fake_run(tmp_path, "FetchPushLabyrinth-ghgg-s0", [0.0, 0.25])
    store(run, 2, LABYRINTH_EPISODES)
    [row] = diagnostics.block_paths(run)
    assert row == {"run": "FetchPushLabyrinth-ghgg-s0", "iteration": 2, "raised": 0.25, "above_walls": 0.25,
                   "fell_off_table": 0.25, "goal_pocket_by_corridor": 0.25, "goal_pocket_not_by_corridor": 0.25}


def test_goal_regions_count_the_goals_in_each_pocket(fake_run, tmp_path):
    # fake_run's goals of iteration 1 lie at x = 1.11, y = 0.6, 0.7, 0.8, 0.9: two in the goal pocket, two in the
    # start pocket, of which y = 0.8 within 5 cm of the middle wall's face (y = 0.77)
    run = fake_run(tmp_path, "FetchPushLabyrinth-ghgg-s0", [0.0, 0.0], goals=True)
    first = diagnostics.goal_regions(run)[0]
    assert first == {"run": "FetchPushLabyrinth-ghgg-s0", "iteration": 1, "stopped": 0, "start_pocket": 0.5,
                     "pressed_against_wall": 0.25, "corridor": 0.0, "goal_pocket": 0.5}


def test_diagnose_paths_prints_each_iteration_the_energy_share_and_where_failed_blocks_ended(fake_run, tmp_path,
                                                                                             capsys):
    run = fake_run(tmp_path, "FetchPushLabyrinth-ghgg-s0", [0.0, 0.25, 0.5])
    store(run, 2, LABYRINTH_EPISODES)
    store(run, 3, LABYRINTH_EPISODES)
    assert main(["diagnose", "paths", str(run), "--iterations", "3", "3"]) == 0
    iteration, energy, ends = map(json.loads, capsys.readouterr().out.splitlines())
    assert iteration == {"iteration": 3, "test_success": 0.5, "block_moved": 0.75, "gripper_z": pytest.approx(
        float(np.mean(LABYRINTH_EPISODES["obs"][..., 2])), abs=1e-3)}
    assert energy["episodes"] == 8 and energy["raised_share_of_episodes"] == 0.25  # over both stored iterations
    assert 0 < energy["raised_share_of_energy"] <= 1
    third = round(1 / 3, 3)
    assert ends == {"failed_episodes": 3, "failed_block_ends": {
        "off_table": third, "start_pocket": third, "corridor": 0.0, "goal_pocket": third, "elsewhere": 0.0}}
    assert main(["diagnose", "paths", str(run), "--iterations", "10", "20"]) == 2
    assert "no replay chunk in iterations" in capsys.readouterr().err


def test_diagnose_paths_refuses_a_run_of_another_scene(fake_run, tmp_path, capsys):
    run = fake_run(tmp_path, "FetchPickNoObstacle-ghgg-s0", [0.0], scene="FetchPickNoObstacle")
    assert main(["diagnose", "paths", str(run)]) == 2
    assert "is a FetchPickNoObstacle run" in capsys.readouterr().err


def test_a_pick_iteration_tells_untouched_pushed_held_and_dropped_blocks_apart():
    start = (1.3, 0.75, REST)
    episodes = chunk([
        path(start, start, start),  # untouched
        path(start, (1.33, 0.75, REST), (1.35, 0.75, REST)),  # pushed along the table
        path(start, (1.3, 0.75, 0.5), (1.3, 0.75, 0.6)),  # lifted in the grip, to the goal
        path(start, (1.3, 0.6, 0.39), (1.3, 0.5, 0.2)),  # pushed off the table
    ], success=[False, False, True, False], grips=[
        path((1.3, 0.75, 0.6),) * 3, path((1.3, 0.75, 0.6),) * 3,
        path(start, (1.3, 0.75, 0.5), (1.3, 0.75, 0.6)), path((1.3, 0.75, 0.6),) * 3])
    row = diagnostics.pick_iteration_row(episodes, REST)
    third = round(1 / 3, 2)
    assert row == {"touched": 0.75, "lifted": 0.25, "held": 0.25, "held_at_end": 0.25, "success": 0.25,
                   "final_distance_median": 0.0,
                   "failed_ends": {"untouched": third, "pushed": third, "in_air": 0.0, "off_table": third}}
    won = chunk([path(start, start)], success=[True])
    assert diagnostics.pick_iteration_row(won, REST)["failed_ends"] == dict.fromkeys(row["failed_ends"])


def test_goal_heights_are_pooled_over_blocks_of_iterations(fake_run, tmp_path, capsys):
    run = fake_run(tmp_path, "FetchPickNoObstacle-ghgg-s0", [0.0, 0.2, 0.4, 0.6], scene="FetchPickNoObstacle",
                   goals=True)
    third = run / "goals" / "000003.npz"
    with np.load(third) as data:
        files = dict(data)
    files["exploration_goals"][:, 2] = 0.6  # iteration 3 asks for a lift everywhere
    np.savez(third, **files)
    assert main(["diagnose", "heights", str(run), "--every", "2"]) == 0
    first, second = map(json.loads, capsys.readouterr().out.splitlines())
    assert first["iterations"] == [1, 2] and first["goals_raised_share"] == 0.0
    assert first["goal_height_median"] == REST and first["test_success"] == 0.1
    assert second["iterations"] == [3, 4] and second["goals_raised_share"] == 0.5
    assert second["goal_height_median"] == pytest.approx((REST + 0.6) / 2) and second["test_success"] == 0.5
    assert main(["diagnose", "heights", str(run), "--every", "0"]) == 2
    assert "--every: expected an integer >= 1, found 0" in capsys.readouterr().err


# A real run of two small G-HGG iterations on a pick scene: replay chunks, goals and a checkpoint with its pool.
TINY_PICK = TrainConfig(
    scene="FetchPickNoObstacle", method="ghgg", iterations=2, seed=1, episodes_per_iteration=4, rollout_batch=2,
    updates_per_episode=5, target_update_every=5, warmup_steps=200, eval_episodes=2,
    normalizer_samples_per_episode=32, agent=AgentConfig(hidden_size=32, batch_size=16),
    replay=ReplayConfig(capacity_episodes=8),
    curriculum=CurriculumConfig(pool_size=6, max_dis_samples=50, graph_shape=(14, 19, 3)))


# The scene's own lattice (not the run's 14 x 19 x 3, which trains as before) is the one `diagnose matching` redoes
# the matching on, 4 times finer in z for two of its metrics: FetchPickNoObstacle's 31 x 31 x 11 made that half a
# minute of shortest paths; on 11 x 11 x 5 the same ten matchings take a second.
TINY_PICK_SCENE = SCENES["FetchPickNoObstacle"].replace(graph_shape=(11, 11, 5))


@pytest.fixture(scope="module")
def tiny_pick_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("diagnose") / "FetchPickNoObstacle-ghgg-s1"
    TrainingRun.create(TINY_PICK, run_dir, scene=TINY_PICK_SCENE, sim_threads=1).run(progress=False)
    return run_dir


def test_diagnose_pick_and_heights_read_a_real_run(tiny_pick_run, capsys):
    assert main(["diagnose", "pick", str(tiny_pick_run)]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    stored = sorted(int(p.stem) for p in (tiny_pick_run / "replay").glob("*.npz"))
    assert [row["iteration"] for row in rows] == stored and stored
    for row in rows:
        assert all(0 <= row[key] <= 1 for key in ("touched", "lifted", "held", "held_at_end", "success"))
        assert row["held"] <= row["lifted"] and row["held_at_end"] <= row["held"]
    assert main(["diagnose", "heights", str(tiny_pick_run), "--every", "1"]) == 0
    assert [json.loads(line)["iterations"] for line in capsys.readouterr().out.splitlines()] == [[1, 1], [2, 2]]


def test_diagnose_matching_redoes_the_runs_matching_under_every_metric(tiny_pick_run, capsys):
    assert main(["diagnose", "matching", str(tiny_pick_run), "--tasks", "3"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    metrics = list(dict.fromkeys(row["metric"] for row in rows))
    assert metrics[:3] == ["euclidean", "graph", "graph_authors_field"] and len(metrics) == 10
    assert "line_of_sight" in metrics
    assert [row["value_term"] for row in rows] == [True, False] * 10
    assert {row["iteration"] for row in rows} == {2}
    for row in rows:
        assert 0 <= row["goals_lifted_share"] <= 1 and row["mean_distance"] >= 0
        if not row["value_term"]:
            assert row["mean_value_term"] == 0


def test_diagnose_test_tells_what_the_test_policy_does_on_evals_tasks(tiny_pick_run, capsys):
    assert main(["diagnose", "test", str(tiny_pick_run), "--episodes", "6"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert main(["eval", str(tiny_pick_run), "--episodes", "6"]) == 0
    assert row["success"] == json.loads(capsys.readouterr().out)["success"]  # the same agent on the same tasks
    assert row["iteration"] == 2 and row["episodes"] == 6 and row["checkpoint"] == "latest"
    assert all(0 <= row[key] <= 1 for key in ("touched", "lifted", "held", "held_at_end"))
    assert row["held"] <= row["lifted"] and row["held_at_end"] <= row["held"]
    assert main(["diagnose", "test", str(tiny_pick_run), "--episodes", "0"]) == 2
    assert "--episodes: expected an integer >= 1, found 0" in capsys.readouterr().err


def test_diagnose_matching_of_an_ldhgg_run_redoes_it_first_with_the_runs_own_learned_distance(tmp_path, capsys):
    run_dir = tmp_path / "FetchPickNoObstacle-ldhgg-s1"
    config = dataclasses.replace(TINY_PICK, method="ldhgg")
    TrainingRun.create(config, run_dir, scene=TINY_PICK_SCENE, sim_threads=1).run(progress=False)
    assert main(["diagnose", "matching", str(run_dir), "--tasks", "3"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    metrics = list(dict.fromkeys(row["metric"] for row in rows))
    assert metrics[:2] == ["learned", "euclidean"] and len(metrics) == 11
    # the learned distance of the run's last matching (kept as distance/000002.npz), not a fresh one
    curriculum = GoalCurriculum(TINY_PICK_SCENE, Method.LDHGG, config.curriculum, obs_dim=1, gamma=0.98,
                                metric=load_distance(run_dir, 2))
    assert rows[0]["max_dis"] == round(curriculum.estimate_max_dis(np.random.default_rng(0)), 4)
    assert rows[0]["max_dis"] != rows[2]["max_dis"]  # the Euclidean's
