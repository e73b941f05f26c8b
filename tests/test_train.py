import csv
import dataclasses
import json
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ghgg.cli import main
from ghgg.core.agent import AgentConfig, init_agent
from ghgg.envs.scenes import OBJECT_REST_Z, SCENES, Box, GoalDistribution
from ghgg.runs.checkpoint import (
    CheckpointError,
    arrays_to_pytree,
    pytree_to_arrays,
    read_arrays,
    read_json,
    write_arrays,
    write_manifest,
)
from ghgg.runs.loading import evaluate_run
from ghgg.runs.recorder import TrainingRun
from ghgg.runs.rundir import TIMING_COLUMNS, RunDirectoryError, read_progress
from ghgg.training import loop as train
from ghgg.training.config import TrainConfig
from ghgg.training.rollout import RolloutMode, rollout

# The runs are tests/conftest.py's small_config: small but complete, every stage of the loop (warm-up, updates,
# curriculum, evaluation, checkpoint), 4 iterations of 4 episodes of FetchPushLabyrinth's 100 steps.


def metric_rows(run_dir):
    with open(run_dir / "progress.csv", newline="") as handle:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(handle)]


@pytest.fixture(scope="module")
def full_run(tmp_path_factory, small_config):
    run_dir = tmp_path_factory.mktemp("runs") / "full"
    trainer = TrainingRun.create(small_config, run_dir)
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


def test_same_seed_gives_identical_progress(full_run, make_run, small_config, tmp_path):
    run_dir, _ = full_run
    make_run("again", small_config)
    assert metric_rows(tmp_path / "again") == metric_rows(run_dir)


def test_another_seed_gives_another_run(full_run, make_run, small_config, tmp_path):
    run_dir, _ = full_run
    make_run("other", small_config, seed=4)
    assert metric_rows(tmp_path / "other") != metric_rows(run_dir)


def test_killed_run_resumed_matches_the_uninterrupted_one(full_run, make_run, small_config):
    run_dir, full = full_run
    killed = make_run("killed", small_config, iterations=2).run_dir
    # A kill after the row of iteration 3 was written but before its checkpoint: the row must go.
    with open(killed / "progress.csv", "a") as handle:
        handle.write("3," + ",".join(["0"] * 14) + "\n")
    resumed = TrainingRun.resume(killed, iterations=4)
    assert resumed.iteration == 2
    resumed.run(progress=False)
    assert metric_rows(killed) == metric_rows(run_dir)
    resumed_arrays, full_arrays = pytree_to_arrays(resumed.trainer.state), pytree_to_arrays(full.trainer.state)
    for key, value in full_arrays.items():  # every parameter, optimiser moment and normaliser statistic
        np.testing.assert_array_equal(resumed_arrays[key], value, err_msg=key)


def test_existing_run_directory_is_refused(full_run, small_config):
    run_dir, _ = full_run
    with pytest.raises(RunDirectoryError, match="already exists.*--resume"):
        TrainingRun.create(small_config, run_dir)


def test_a_run_being_trained_cannot_be_resumed_by_a_second_process(make_run, small_config):
    first = make_run("run", small_config, run=False, iterations=1)
    with pytest.raises(RunDirectoryError, match="another process"):
        TrainingRun.resume(first.run_dir)
    del first  # the lock goes with the trainer


@pytest.fixture(scope="module")
def one_iteration(tmp_path_factory, small_config):
    """A finished run of one iteration, for tests that damage a copy of it (`one_iteration_copy`)."""
    run = TrainingRun.create(dataclasses.replace(small_config, iterations=1), tmp_path_factory.mktemp("one") / "run")
    run.run(progress=False)
    run.close()
    return run.run_dir


@pytest.fixture
def one_iteration_copy(one_iteration, tmp_path):
    return Path(shutil.copytree(one_iteration, tmp_path / "run"))


def test_incompatible_checkpoint_is_refused(one_iteration_copy):
    run_dir = one_iteration_copy
    raw = json.loads((run_dir / "config.json").read_text())
    raw["config"]["agent"]["hidden_size"] = 64
    (run_dir / "config.json").write_text(json.dumps(raw))
    with pytest.raises(CheckpointError, match="another configuration"):
        TrainingRun.resume(run_dir)


def test_truncated_checkpoint_is_refused(one_iteration_copy):
    run_dir = one_iteration_copy
    agent_file = run_dir / "checkpoint" / "agent.npz"
    agent_file.write_bytes(agent_file.read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        TrainingRun.resume(run_dir)
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        evaluate_run(run_dir, episodes=2)


# ------------------------------------------------------------------------------------------------ evaluation

# A block resting away from the gripper, goals either on it or 23 cm away: a policy that does not move
# succeeds exactly on the tasks whose goal is the block's start; one that pushes the block away never does.
STILL_START = (1.25, 0.62, OBJECT_REST_Z)
STILL = SCENES["FetchPush"].replace(name="StillBlock", object_start=Box(STILL_START, (0.0, 0.0, 0.0)),
                                    goal=GoalDistribution(points=(STILL_START, (1.25, 0.85, OBJECT_REST_Z))),
                                    max_episode_steps=20)
STILL_CONFIG = TrainConfig(method="her", iterations=1, episodes_per_iteration=2, rollout_batch=2, warmup_steps=0,
                           updates_per_episode=1, target_update_every=1, eval_episodes=20,
                           agent=AgentConfig(hidden_size=8, hidden_layers=1, batch_size=4))
PUSH_AWAY = (-0.45, -0.65, -0.6, 0.0)  # down onto the block and on through it, away from both goals


def constant_policy(arrays, action):
    """Agent arrays whose policy is pi(s) = action for every input (zero output weights, bias atanh(action))."""
    last = max(int(key.split("[")[1].split("]")[0]) for key in arrays if key.startswith(".actor_params["))
    arrays = dict(arrays)
    arrays[f".actor_params[{last}]['w']"] = np.zeros_like(arrays[f".actor_params[{last}]['w']"])
    arrays[f".actor_params[{last}]['b']"] = np.arctanh(np.float32(action))
    return arrays


def set_policy(directory, action):
    write_arrays(directory / "agent.npz", constant_policy(read_arrays(directory / "agent.npz"), action))
    manifest = read_json(directory / "manifest.json")
    write_manifest(directory, sorted(manifest["files"]), {k: v for k, v in manifest.items() if k != "files"})


def goals_on_the_start(seed, n):
    """Fraction of the tasks drawn for `seed` (object starts, then goals, as every evaluation draws them) whose
    goal is the block's start."""
    rng = np.random.default_rng(seed)
    STILL.sample_object_starts(rng, n)
    return float(np.mean(np.all(STILL.goal.sample(rng, n) == STILL_START, axis=1)))


def test_evaluation_success_is_the_fraction_of_tasks_the_policy_solves(tmp_path, capsys):
    run_dir = tmp_path / "run"
    trainer = TrainingRun.create(STILL_CONFIG, run_dir, scene=STILL)
    trainer.run(progress=False)
    expected = goals_on_the_start(7, 20)
    assert 0.2 < expected < 0.8
    # In the loop: the trainer's own evaluation of a policy that stands still.
    trainer.trainer.state = arrays_to_pytree(trainer.trainer.state, constant_policy(pytree_to_arrays(trainer.trainer.state), (0, 0, 0, 0)),
                                     "agent")
    assert trainer.trainer.evaluate(20, np.random.default_rng(7)) == expected
    trainer.close()
    # From the run directory: the latest checkpoint stands still, best/ pushes the block away.
    set_policy(run_dir / "checkpoint", (0.0, 0.0, 0.0, 0.0))
    set_policy(run_dir / "best", PUSH_AWAY)
    assert evaluate_run(run_dir, episodes=20, seed=7)["success"] == expected
    assert evaluate_run(run_dir, episodes=20, seed=7, which="best")["success"] == 0.0
    assert main(["eval", str(run_dir), "--episodes", "20", "--seed", "7"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["success"] == expected and result["iteration"] == 1 and result["checkpoint"] == "latest"


# -------------------------------------------------------------------------------------------- rollout modes


class StillEnv:
    """N environments whose observation never changes; records the actions it is given."""

    obs_dim, goal_dim, action_dim = 25, 3, 4

    def __init__(self, n, horizon=50):
        self.num_envs = n
        self.scene = SimpleNamespace(max_episode_steps=horizon)
        self.actions = []

    def reset(self, object_positions, goals):
        self.observation = {"observation": np.ones((self.num_envs, 25)), "achieved_goal": object_positions,
                            "desired_goal": goals}
        return self.observation

    def step(self, action):
        self.actions.append(np.array(action))
        return SimpleNamespace(observation=self.observation, success=np.zeros(self.num_envs, bool))


def half_policy():
    """An agent state whose policy is 0.5 in every action dimension."""
    import jax

    state = init_agent(jax.random.key(0), 25, 3, 4, AgentConfig(hidden_size=8, hidden_layers=1))
    return arrays_to_pytree(state, constant_policy(pytree_to_arrays(state), (0.5,) * 4), "agent")


def run_mode(mode, n=200, **kwargs):
    env = StillEnv(n)
    rng = np.random.default_rng(0)
    episodes = rollout(env, half_policy(), np.zeros((n, 3)), np.zeros((n, 3)), rng, mode=mode, **kwargs)
    np.testing.assert_allclose(episodes.action, np.stack(env.actions, axis=1), rtol=1e-6)  # stored as float32
    return episodes.action.reshape(-1, 4), rng  # [N * T, 4]


def test_the_deterministic_mode_is_the_policy_and_draws_nothing():
    actions, rng = run_mode(RolloutMode.DETERMINISTIC, n=3)
    np.testing.assert_allclose(actions, 0.5, rtol=1e-6)
    assert rng.bit_generator.state == np.random.default_rng(0).bit_generator.state


def test_the_random_mode_is_uniform_and_ignores_the_policy(monkeypatch):
    monkeypatch.setattr(train.agent, "act", lambda *args: pytest.fail("the warm-up must not ask the policy"))
    actions, _ = run_mode(RolloutMode.RANDOM)
    assert actions.min() >= -1.0 and actions.max() <= 1.0
    assert abs(actions.mean()) < 0.02 and actions.var() == pytest.approx(1 / 3, rel=0.03)


def test_the_explore_mode_adds_gaussian_noise_to_the_policy():
    actions, _ = run_mode(RolloutMode.EXPLORE, random_action_prob=0.0, action_noise_std=0.2)
    noise = actions - 0.5  # clipped at 1 = 2.5 std above the policy: the std is a little below 0.2
    assert abs(noise.mean()) < 0.01 and 0.19 < noise.std() < 0.2
    assert actions.max() == 1.0


def test_the_explore_mode_replaces_whole_actions_by_uniform_ones_with_probability_p():
    actions, _ = run_mode(RolloutMode.EXPLORE, random_action_prob=0.3, action_noise_std=0.0)
    policy_rows = np.all(np.isclose(actions, 0.5), axis=1)
    assert 1 - policy_rows.mean() == pytest.approx(0.3, abs=0.015)  # 10,000 env steps
    uniform = actions[~policy_rows]
    assert not np.isclose(uniform, 0.5).any()  # all four dimensions drawn at once
    assert uniform.min() < -0.99 and uniform.max() > 0.99


def test_a_rollout_mode_is_one_of_three():
    assert {m.value for m in RolloutMode} == {"random", "explore", "deterministic"}
    with pytest.raises(ValueError, match=r"rollout mode: expected one of \['random', 'explore', 'deterministic'\]"):
        run_mode("explor", n=1)


def test_the_trainer_warms_up_explores_with_the_authors_noise_and_tests_deterministically(monkeypatch, make_run,
                                                                                              small_config):
    assert (TrainConfig.random_action_prob, TrainConfig.action_noise_std) == (0.3, 0.2)  # the authors'
    calls = []
    real = train.rollout

    def spy(env, state, starts, goals, rng, *, mode, random_action_prob=0.0, action_noise_std=0.0):
        calls.append((mode, env.num_envs, random_action_prob, action_noise_std))
        return real(env, state, starts, goals, rng, mode=mode, random_action_prob=random_action_prob,
                    action_noise_std=action_noise_std)

    monkeypatch.setattr(train, "rollout", spy)
    make_run("run", small_config, iterations=2)
    # small_config: 4 episodes of 100 steps per iteration in batches of 2, warm-up 500 steps: the batches start at
    # 0, 200 | 400, 600 steps; each iteration ends with 3 test episodes.
    random, explore, test = (RolloutMode.RANDOM, 2, 0.3, 0.2), (RolloutMode.EXPLORE, 2, 0.3, 0.2), \
        (RolloutMode.DETERMINISTIC, 3, 0.0, 0.0)
    assert calls == [random, random, test, random, explore, test]


# ------------------------------------------------------------------------------ rollout_batch 1 and 50


def count_work(monkeypatch, run_dir, rollout_batch, warmup_steps, iterations=2):
    """Per iteration: episodes rolled out, env steps, updates and target updates of a tiny 50-episode run."""
    config = TrainConfig(method="her", iterations=iterations, seed=0, episodes_per_iteration=50,
                         rollout_batch=rollout_batch, updates_per_episode=2, target_update_every=2,
                         warmup_steps=warmup_steps, eval_episodes=1, normalizer_samples_per_episode=4,
                         agent=AgentConfig(hidden_size=8, hidden_layers=1, batch_size=4))
    counts = []
    real_rollout, real_update = train.rollout, train.agent.update_many

    def spy_rollout(env, *args, mode, **kwargs):
        if mode is not RolloutMode.DETERMINISTIC:
            counts[-1]["episodes"] += env.num_envs
        return real_rollout(env, *args, mode=mode, **kwargs)

    def spy_update(state, batches, *, target_update_every, **options):
        updates = batches["reward"].shape[0]
        counts[-1]["updates"] += updates
        # update_many moves the targets after every k-th update of a call (tests/test_agent.py), so a call's
        # size decides its count: chunks that are not multiples of k would lose target updates here.
        counts[-1]["target_updates"] += updates // target_update_every
        return real_update(state, batches, target_update_every=target_update_every, **options)

    with monkeypatch.context() as patch:
        patch.setattr(train, "rollout", spy_rollout)
        patch.setattr(train.agent, "update_many", spy_update)
        trainer = TrainingRun.create(config, run_dir, scene=SCENES["FetchPush"].replace(max_episode_steps=10))
        for _ in range(iterations):
            counts.append({"episodes": 0, "updates": 0, "target_updates": 0})
            counts[-1]["env_steps"] = trainer.run_iteration()["env_steps"]
        trainer.close()
    return counts


def test_rollout_batch_1_and_50_do_the_same_work(monkeypatch, tmp_path):
    one, fifty = (count_work(monkeypatch, tmp_path / str(batch), batch, 0) for batch in (1, 50))
    assert one == fifty
    assert one[0] == {"episodes": 50, "env_steps": 500, "updates": 100, "target_updates": 50}


def test_where_the_warm_up_ends_rollout_batch_1_starts_updating_earlier_in_the_iteration(monkeypatch, tmp_path):
    # Warm-up = exactly one iteration of steps (as the default 10,000 = two). The warm-up is checked after
    # each batch: with rollout_batch=1 only the iteration's last episode earns its updates (the authors'
    # schedule), with 50 the whole batch does. From the next iteration on both do the same work.
    one, fifty = (count_work(monkeypatch, tmp_path / str(batch), batch, 500) for batch in (1, 50))
    assert one[0]["updates"] == 2 and fifty[0]["updates"] == 100
    assert one[1:] == fifty[1:] and [c["episodes"] for c in one] == [c["episodes"] for c in fifty] == [50] * 2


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


@pytest.mark.parametrize("learner", [{"critic_layer_norm": True}, {"twin_critics": True, "target_noise": 0.2}],
                         ids=["critic layer norm", "TD3"])
def test_a_learner_of_the_recipes_candidates_trains_checkpoints_and_resumes_bit_for_bit(make_run, tiny_config,
                                                                                        learner):
    config = dataclasses.replace(tiny_config, iterations=3, agent=dataclasses.replace(tiny_config.agent, **learner))
    full = make_run("full", config)
    killed = make_run("killed", config, iterations=2)
    resumed = TrainingRun.resume(killed.run_dir, iterations=3)
    resumed.run(progress=False)
    assert metric_rows(resumed.run_dir) == metric_rows(full.run_dir)
    arrays = pytree_to_arrays(resumed.trainer.state)
    if learner.get("critic_layer_norm"):
        assert any(key.endswith("['scale']") for key in arrays)  # the norm's parameters are in the checkpoint
    else:
        assert arrays[".critic_params[0]['w']"].shape[0] == 2  # both critics are
    for key, value in pytree_to_arrays(full.trainer.state).items():
        np.testing.assert_array_equal(arrays[key], value, err_msg=key)
    resumed.close()
