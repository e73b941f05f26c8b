import csv
import json

import numpy as np
import pytest

from ghgg.agent import AgentConfig
from ghgg.checkpoint import CheckpointError, pytree_to_arrays
from ghgg.cli import main
from ghgg.curriculum import CurriculumConfig
from ghgg.replay import ReplayConfig
from ghgg.train import TIMING_COLUMNS, RunDirectoryError, TrainConfig, Trainer, evaluate_run, read_progress

# A small but complete run: every stage of the loop (warm-up, updates, curriculum, evaluation, checkpoint).
TINY = TrainConfig(
    scene="FetchPushLabyrinth", method="ghgg", iterations=4, seed=3, episodes_per_iteration=4, rollout_batch=2,
    updates_per_episode=5, target_update_every=4, warmup_steps=500, eval_episodes=3,
    normalizer_samples_per_episode=32,
    agent=AgentConfig(hidden_size=32, batch_size=16),
    replay=ReplayConfig(capacity_episodes=6),  # wraps around within the run
    curriculum=CurriculumConfig(pool_size=6, max_dis_samples=50, graph_shape=(14, 19, 3)),
)


def metric_rows(run_dir):
    with open(run_dir / "progress.csv", newline="") as handle:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(handle)]


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("runs") / "full"
    trainer = Trainer.create(TINY, run_dir)
    trainer.run(progress=False)
    return run_dir, trainer


def test_a_run_writes_its_directory(full_run):
    run_dir, trainer = full_run
    rows = metric_rows(run_dir)
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3, 4]
    assert [int(r["env_steps"]) for r in rows] == [400, 800, 1200, 1600]
    assert rows[0]["critic_loss"] == "nan" and rows[-1]["critic_loss"] != "nan"  # no updates during warm-up
    config = json.loads((run_dir / "config.json").read_text())
    assert config["config"]["method"] == "ghgg" and config["scene_definition"]["name"] == "FetchPushLabyrinth"
    goals = np.load(run_dir / "goals" / "000004.npz")
    assert goals["exploration_goals"].shape == (4, 3) and goals["target_goals"].shape == (4, 3)
    assert (run_dir / "checkpoint" / "manifest.json").exists() and (run_dir / "best" / "agent.npz").exists()
    # capacity 6 episodes = the last 2 iterations of 4 episodes: only their episodes are kept for a resume
    assert sorted(p.name for p in (run_dir / "replay").iterdir()) == ["000003.npz", "000004.npz"]
    progress = read_progress(run_dir)
    assert np.all(progress["sim_s"] > 0) and np.all(progress["eval_s"] > 0)


def test_same_seed_gives_identical_progress(full_run, tmp_path):
    run_dir, _ = full_run
    Trainer.create(TINY, tmp_path / "again").run(progress=False)
    assert metric_rows(tmp_path / "again") == metric_rows(run_dir)


def test_another_seed_gives_another_run(full_run, tmp_path):
    run_dir, _ = full_run
    config = TrainConfig(**{**TINY.__dict__, "seed": 4})
    Trainer.create(config, tmp_path / "other").run(progress=False)
    assert metric_rows(tmp_path / "other") != metric_rows(run_dir)


def test_killed_run_resumed_matches_the_uninterrupted_one(full_run, tmp_path):
    run_dir, full = full_run
    killed = tmp_path / "killed"
    Trainer.create(TrainConfig(**{**TINY.__dict__, "iterations": 2}), killed).run(progress=False)
    # A kill after the row of iteration 3 was written but before its checkpoint: the row must go.
    with open(killed / "progress.csv", "a") as handle:
        handle.write("3," + ",".join(["0"] * 14) + "\n")
    resumed = Trainer.resume(killed, iterations=4)
    assert resumed.iteration == 2
    resumed.run(progress=False)
    assert metric_rows(killed) == metric_rows(run_dir)
    resumed_arrays, full_arrays = pytree_to_arrays(resumed.state), pytree_to_arrays(full.state)
    for key, value in full_arrays.items():  # every parameter, optimiser moment and normaliser statistic
        np.testing.assert_array_equal(resumed_arrays[key], value, err_msg=key)


def test_existing_run_directory_is_refused(full_run):
    run_dir, _ = full_run
    with pytest.raises(RunDirectoryError, match="already exists.*--resume"):
        Trainer.create(TINY, run_dir)


def test_a_run_being_trained_cannot_be_resumed_by_a_second_process(tmp_path):
    run_dir = tmp_path / "run"
    first = Trainer.create(TrainConfig(**{**TINY.__dict__, "iterations": 1}), run_dir)
    with pytest.raises(RunDirectoryError, match="another process"):
        Trainer.resume(run_dir)
    del first  # the lock goes with the trainer


def test_incompatible_checkpoint_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    Trainer.create(TrainConfig(**{**TINY.__dict__, "iterations": 1}), run_dir).run(progress=False)
    raw = json.loads((run_dir / "config.json").read_text())
    raw["config"]["agent"]["hidden_size"] = 64
    (run_dir / "config.json").write_text(json.dumps(raw))
    with pytest.raises(CheckpointError, match="another configuration"):
        Trainer.resume(run_dir)


def test_truncated_checkpoint_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    Trainer.create(TrainConfig(**{**TINY.__dict__, "iterations": 1}), run_dir).run(progress=False)
    agent_file = run_dir / "checkpoint" / "agent.npz"
    agent_file.write_bytes(agent_file.read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        Trainer.resume(run_dir)
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        evaluate_run(run_dir, episodes=2)


def test_eval_command_reports_success(full_run, capsys):
    run_dir, _ = full_run
    assert main(["eval", str(run_dir), "--episodes", "2", "--checkpoint", "best"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["episodes"] == 2 and 0.0 <= result["success"] <= 1.0


def test_cli_errors_are_clear_and_lose_nothing(full_run, tmp_path, capsys):
    run_dir, _ = full_run
    before = (run_dir / "progress.csv").read_text()
    assert main(["train", "--run-dir", str(run_dir)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (run_dir / "progress.csv").read_text() == before
    assert main(["train", "--scene", "NoSuchScene", "--run-dir", str(tmp_path / "x")]) == 2
    assert "unknown scene" in capsys.readouterr().err
    assert main(["train", "--run-dir", str(tmp_path / "y"), "agent.gama=0.9"]) == 2
    assert "unknown key 'gama'" in capsys.readouterr().err
    assert main(["train", "--run-dir", str(tmp_path / "z"), "agent.gamma=1.5"]) == 2
    assert "gamma" in capsys.readouterr().err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists() and not (tmp_path / "z").exists()


def test_config_validation_names_the_field():
    with pytest.raises(ValueError, match="rollout_batch"):
        TrainConfig(episodes_per_iteration=50, rollout_batch=7)
    with pytest.raises(ValueError, match="method"):
        TrainConfig(method="dqn")
