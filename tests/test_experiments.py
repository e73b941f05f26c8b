"""The one-off studies in experiments/: each runs, as its README gives it, on something tiny (a few resets or
episodes, a one-iteration run, a scratch data folder), and the self-contained stepper of the MuJoCo-version studies
steps exactly as ghgg's FetchBatch does under this MuJoCo."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ghgg.core.agent import AgentConfig
from ghgg.core.curriculum import CurriculumConfig
from ghgg.core.learned_distance import LearnedDistanceConfig
from ghgg.envs.scenes import FETCH_PICK_AND_THROW, GripperWeld
from ghgg.envs.sim import FetchBatch
from ghgg.runs.checkpoint import read_arrays
from ghgg.runs.recorder import TrainingRun
from ghgg.runs.rundir import newest_checkpoint
from ghgg.training.config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"
RESULTS = ROOT / "results"
# The throw studies' scene: the agents were trained with this MuJoCo's weld.
THROW_SCENE = FETCH_PICK_AND_THROW.replace(gripper_weld=GripperWeld.MUJOCO3)


def study(script: str, *args, env: dict[str, str] | None = None, timeout: int = 600) -> str:
    """Run experiments/<script> as its README does (from the repository root); its stdout."""
    done = subprocess.run([sys.executable, str(EXPERIMENTS / script), *map(str, args)], cwd=ROOT,
                          env={**os.environ, **(env or {})}, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{script} {args}: {done.stderr[-3000:]}"
    return done.stdout


def tiny_run(root: Path, scene: str) -> Path:
    """A trained agent of one tiny HER iteration: all a study that replays a run's policy needs."""
    run_dir = root / f"{scene}-her-s0"
    config = TrainConfig(scene=scene, method="her", iterations=1, seed=0, episodes_per_iteration=2, rollout_batch=2,
                         warmup_steps=0, updates_per_episode=2, target_update_every=2, eval_episodes=2,
                         agent=AgentConfig(hidden_size=16, batch_size=8))
    TrainingRun.create(config, run_dir, sim_threads=1).run(progress=False)
    return run_dir


@pytest.fixture(scope="module")
def throw_run(tmp_path_factory):
    return tiny_run(tmp_path_factory.mktemp("throw"), "FetchPickAndThrow")


# --------------------------------------------------------------------------------- the self-contained stepper

@pytest.fixture(scope="module")
def stepper(tmp_path_factory):
    """experiments/pick_physics/throw_versions.py, imported as its sibling scripts import it, and the MJCF of the
    throw scene as its export writes it."""
    folder = str(EXPERIMENTS / "pick_physics")
    sys.path.insert(0, folder)  # the test's import path, as Python sets it for a script run from that folder
    try:
        import mujoco_versions_setup
        import throw_versions
    finally:
        sys.path.remove(folder)
    xml = tmp_path_factory.mktemp("stepper") / "FetchPickAndThrow.xml"
    xml.write_text(mujoco_versions_setup.mjcf_for_mujoco2(THROW_SCENE)[0])
    return throw_versions, xml


@pytest.mark.parametrize("weld", [GripperWeld.MUJOCO3, GripperWeld.MUJOCO2])
def test_the_throw_stepper_steps_and_observes_as_fetchbatch_bit_for_bit(stepper, weld):
    tv, xml = stepper
    scene = THROW_SCENE.replace(gripper_weld=weld)
    n = 4
    with FetchBatch(scene, n, nthread=1) as batch:
        ours = batch.reset(seed=3)["observation"]
        states = {field: np.stack([np.array(getattr(batch.get_data(i), field)) for i in range(n)])
                  for field in tv.STATE_FIELDS}
        states["time"] = np.array([batch.get_data(i).time for i in range(n)])
        env = tv.Env(xml, n=n, weld="native" if weld is GripperWeld.MUJOCO3 else "mujoco2")
        theirs = env.reset(states)
        assert np.array_equal(theirs, ours)
        rng = np.random.default_rng(0)
        for step in range(40):
            actions = rng.uniform(-1.2, 1.2, (n, 4))  # beyond the action range too: both clip
            ours, theirs = batch.step(actions).observation["observation"], env.step(actions)
            assert np.array_equal(theirs, ours), f"step {step}: {np.abs(theirs - ours).max()}"


def test_the_stepper_tells_the_welds_apart(stepper):
    """The comparison above means something only if the two welds step differently."""
    tv, xml = stepper
    with FetchBatch(THROW_SCENE, 1, nthread=1) as batch:
        batch.reset(seed=3)
        data = batch.get_data(0)
        states = {field: np.array(getattr(data, field))[None] for field in tv.STATE_FIELDS}
        states["time"] = np.array([data.time])
    paths = {}
    for weld in ("native", "mujoco2"):
        env = tv.Env(xml, n=1, weld=weld)
        env.reset(states)
        for _ in range(20):
            obs = env.step(np.array([[1.0, 0.0, 0.0, 0.0]]))
        paths[weld] = obs
    assert not np.array_equal(paths["native"], paths["mujoco2"])


# ---------------------------------------------------------------------------------------- pick_physics studies

def test_mujoco_versions_every_mode_on_a_few_episodes(tmp_path):
    data = {"MUJOCO_VERSIONS_DATA": str(tmp_path / "mujoco_versions")}
    study("pick_physics/mujoco_versions_setup.py", "export", "--resets", 3, env=data)
    assert {p.name for p in (tmp_path / "mujoco_versions").iterdir()} == {
        "FetchPickNoObstacle.xml", "resets.npz", "export.json"}
    study("pick_physics/mujoco_versions.py", "actions", "--episodes", 3, env=data)
    study("pick_physics/mujoco_versions.py", "run", "--closed", 2, "--free", 2, env=data)
    study("pick_physics/mujoco_versions.py", "run", "--tag", "nudged", "--perturb", 1e-9, "--closed", 2, "--free", 2,
          env=data)
    study("pick_physics/mujoco_versions_setup.py", "crosscheck", "--episodes", 3, env=data)
    crosscheck = json.loads((tmp_path / "mujoco_versions" / "crosscheck.json").read_text())
    for kind in ("scripted", "random"):  # ghgg's FetchBatch and the plain stepper, bit for bit
        assert all(crosscheck[kind][f"{key}_bitwise_equal"] for key in ("grip", "block", "fingers")), crosscheck
    out = tmp_path / "mujoco_versions.json"
    study("pick_physics/mujoco_versions.py", "compare", mujoco.__version__, "nudged", "--out", out, env=data)
    compared = json.loads(out.read_text())
    assert compared["model_mismatches"] == [] and compared["paired"]["free_space"]["episodes"] == 2


@pytest.mark.skipif(not Path(os.environ.get("MUJOCO237_PYTHON", "/tmp/mj237/bin/python")).is_file(),
                    reason="needs a Python with mujoco==2.3.7 at $MUJOCO237_PYTHON or /tmp/mj237/bin/python "
                           "(results/pick_physics/mujoco_versions.md gives the two lines that make one)")
def test_mujoco_versions_runs_under_mujoco_2_3_7(tmp_path):
    data = {"MUJOCO_VERSIONS_DATA": str(tmp_path / "mujoco_versions")}
    study("pick_physics/mujoco_versions_setup.py", "export", "--resets", 2, env=data)
    study("pick_physics/mujoco_versions.py", "actions", "--episodes", 2, env=data)
    old = os.environ.get("MUJOCO237_PYTHON", "/tmp/mj237/bin/python")
    done = subprocess.run([old, str(EXPERIMENTS / "pick_physics" / "mujoco_versions.py"), "run", "--closed", "2",
                           "--free", "2"], cwd=ROOT, env={**os.environ, **data}, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "mujoco_versions" / "stats_2.3.7.json").is_file()


def test_throw_versions_every_mode_on_one_reset_per_bin(tmp_path, throw_run):
    data = {"THROW_VERSIONS_DATA": str(tmp_path / "throw_versions")}
    study("pick_physics/throw_versions_setup.py", "export", "--per-bin", 1, env=data)
    study("pick_physics/throw_versions_setup.py", "policy", throw_run, "--name", "tiny", env=data)
    study("pick_physics/throw_versions.py", "run", "--agent", "tiny", env=data)
    study("pick_physics/throw_versions.py", "run", "--agent", "tiny", "--weld", "mujoco2", env=data)
    study("pick_physics/throw_versions.py", "replay", "--source", f"tiny_{mujoco.__version__}", env=data)
    study("pick_physics/throw_versions.py", "reach", env=data)
    for weld in ("native", "mujoco2"):
        study("pick_physics/throw_versions_setup.py", "crosscheck", throw_run, "--name", "tiny", "--weld", weld,
              env=data)
    for name in ("crosscheck_tiny.json", "crosscheck_tiny_mujoco2.json"):  # FetchBatch = the stepper, bit for bit
        check = json.loads((tmp_path / "throw_versions" / name).read_text())["fetchbatch_with_numpy_policy"]
        assert check["action_bitwise_equal"] and check["grip_bitwise_equal"] and check["block_bitwise_equal"], name
    out = tmp_path / "throw_versions.json"
    study("pick_physics/throw_versions.py", "compare", "--agents", "tiny", "--out", out, env=data)
    compared = json.loads(out.read_text())
    assert compared["episodes"] == 8 and set(compared["crosschecks_under_4.1"]) == {"tiny", "tiny_mujoco2"}


def test_throw_reach_probe(tmp_path):
    printed = study("pick_physics/throw_reach.py", "probe", "--weld", "mujoco2",
                    env={"THROW_REACH_OUT": str(tmp_path)})
    assert printed.startswith("64 episodes in ") and len(printed.splitlines()) == 17


def test_draw_pictures_the_scripted_pick_and_place(tmp_path):
    study("pick_physics/draw.py", "--seeds", 2, "--out", tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "FetchPickAndThrow.png", "FetchPickAndThrow_mujoco3_weld.png", "FetchPickNoObstacle.png",
        "FetchPickObstacle.png", "scripted.json"]
    scripted = json.loads((tmp_path / "scripted.json").read_text())
    assert all(entry["seeds"] == [0, 1] and len(entry["success"]) == 2 for entry in scripted.values())
    committed = json.loads((RESULTS / "pick_physics" / "scripted.json").read_text())
    for name, entry in scripted.items():  # seeds 0 and 1 do as they did in the committed ten
        assert entry["success"] == committed[name]["success"][:2], name


# ------------------------------------------------------------------------------------------- other studies

def test_start_states_measure_on_a_few_resets(tmp_path):
    out = tmp_path / "start_states.json"
    study("start_states/measure.py", "--resets", 24, "--out", out)
    measured = json.loads(out.read_text())
    assert measured["resets"] == 24 and set(measured["scenes"]) == {
        "FetchPushLabyrinth", "FetchPickObstacle", "FetchPickNoObstacle", "FetchPickAndThrow"}


def test_authors_setup_reproduces_its_committed_result_under_this_mujoco(tmp_path):
    study("start_states/authors_setup.py", "--out", tmp_path)
    name = f"authors_setup_{mujoco.__version__}.json"
    committed = RESULTS / "start_states" / name
    if not committed.is_file():
        pytest.skip(f"no committed {name} to compare with")
    assert json.loads((tmp_path / name).read_text()) == json.loads(committed.read_text())


def test_throw_bins_and_far_throws_on_a_tiny_run(throw_run):
    bins = json.loads(study("pick_and_throw/throw_bins.py", throw_run, "--episodes-per-bin", 1))
    assert bins["episodes_per_bin"] == 1 and len(bins["bins"]) == 8
    far = json.loads(study("pick_and_throw/far_throws.py", throw_run, "--episodes-per-bin", 1))
    assert far["episodes"] == 4 and len(far["episodes_detail"]) == 4  # the four far bins


def test_throw_bins_refuses_a_run_of_a_scene_without_bins(tmp_path):
    run = tiny_run(tmp_path, "FetchPush")
    done = subprocess.run([sys.executable, str(EXPERIMENTS / "pick_and_throw" / "throw_bins.py"), str(run)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and "whose goals are a box, not bins" in done.stderr


def test_same_policy_both_welds_on_a_tiny_run(tmp_path):
    run = tiny_run(tmp_path, "FetchPickNoObstacle")
    rows = [json.loads(line) for line in study("pick_noobstacle/same_policy_both_welds.py", run, "--episodes", 2)
            .splitlines()]
    assert [(row["goals"], row["mode"]) for row in rows] == [
        ("targets", "explore"), ("targets", "deterministic"), ("under_targets", "explore"),
        ("under_targets", "deterministic")]
    assert all(set(row) >= {"mujoco2", "mujoco3"} for row in rows)


def test_learner_losses_draws_the_committed_picture_again(tmp_path):
    out = tmp_path / "learner_losses.png"
    report = json.loads(study("paper_runs/learner_losses.py", "--out", out))
    assert [(entry["scene"], entry["method"]) for entry in report][:2] == [
        ("FetchPickNoObstacle", "her"), ("FetchPickNoObstacle", "hgg")]
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_all_queues_results_plan_from_a_copy_of_the_committed_code(tmp_path):
    """experiments/run_all.sh, run in a scratch checkout with a stand-in Python that prints what it is asked."""
    if shutil.which("git") is None:
        pytest.skip("needs git")
    checkout = tmp_path / "checkout"
    (checkout / "experiments").mkdir(parents=True)
    (checkout / "results").mkdir()
    (checkout / "src").mkdir()
    shutil.copy(EXPERIMENTS / "run_all.sh", checkout / "experiments" / "run_all.sh")
    (checkout / "results" / "plan.toml").write_text("# the queue\n")
    (checkout / "src" / "marker.py").write_text("")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    for command in (["init", "-q"], ["add", "."], ["commit", "-q", "-m", "c"]):
        subprocess.run([*git, *command], cwd=checkout, check=True)
    fake = tmp_path / "python"
    fake.write_text("#!/bin/sh\necho \"$PYTHONPATH $*\"\n")
    fake.chmod(0o755)
    done = subprocess.run(["bash", str(checkout / "experiments" / "run_all.sh")], env={**os.environ, "PYTHON": str(fake)},
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == (f"{checkout}/runs/queue-src/src -m ghgg.cli sweep --plan "
                                            "runs/queue-src/results/plan.toml --jobs 2")
    assert (checkout / "runs" / "queue-src" / "results" / "plan.toml").read_text() == "# the queue\n"


def test_push_forward_runs_each_case_with_each_seed_and_refuses_a_case_without_a_label_before_any_run():
    lines = [json.loads(line) for line in study("push_forward.py", "--case",
                                                "explore=random_action_prob=0.2,action_noise_std=0.1",
                                                "--seeds", "3", "4", "--iterations", "2",
                                                "--method", "hgg").splitlines()]
    assert [(row["case"], row["method"], row["seed"]) for row in lines] == [("explore", "hgg", 3),
                                                                            ("explore", "hgg", 4)]
    # HGG's curriculum cannot have stopped before its first iteration's end
    assert all(row["goals_stopped_at"] is None or 1 <= row["goals_stopped_at"] <= 2 for row in lines)
    assert lines[0]["overrides"] == ["random_action_prob=0.2", "action_noise_std=0.1"]
    assert all(len(row["test_success"]) == 2 and row["mean_iterations_5_10"] is None for row in lines)
    done = subprocess.run([sys.executable, str(EXPERIMENTS / "push_forward.py"), "--case", "agent.gamma=0.9"],
                          cwd=ROOT, capture_output=True, text=True)
    assert done.returncode != 0 and "expected LABEL=KEY=VALUE" in done.stderr


def test_wall_clock_prices_iterations_after_the_stop_at_hers_and_refuses_a_benchmark_without_a_runs_case(
        tmp_path, fake_run):
    paper = fake_run(tmp_path, "paper-s0", [0.0] * 3 + [1.0] * 7, stop=3)  # smoothed 0.9 first at 6
    plus = fake_run(tmp_path, "plus-s0", [0.0] * 2 + [1.0] * 8, preset="plus")  # at 5, never stopped
    never = fake_run(tmp_path, "never-s0", [0.0] * 10, preset="plus")
    benchmark = tmp_path / "recipes.json"
    cases = {"paper": {"wall_s": 10.0}, "plus": {"wall_s": 10.0}, "her": {"wall_s": 8.0}}
    benchmark.write_text(json.dumps({"scene": "FetchPushLabyrinth", "cases": cases}))
    result = json.loads(study("wall_clock.py", "--benchmark", benchmark, "--group", "paper", paper,
                              "--group", "plus", plus, "--group", "half", plus, never))
    groups = result["groups"]
    assert [(run["first_iteration"], run["stopped_at"], run["seconds"]) for run in groups["paper"]["runs"]] == [
        (6, 3, 3 * 10.0 + 3 * 8.0)]
    assert groups["plus"]["runs"][0]["seconds"] == 50.0 and groups["plus"]["ratio"] == round(50 / 54, 3)
    assert groups["half"]["median_seconds"] is None and groups["half"]["ratio"] is None  # one of two never gets there
    # A reference that never gets there has no seconds to divide by: no ratio, not the next group's own 1.0.
    slow = json.loads(study("wall_clock.py", "--benchmark", benchmark, "--group", "paper", never, "--group", "plus",
                            plus))["groups"]
    assert slow["paper"]["ratio"] is None and slow["plus"]["median_seconds"] == 50.0 and slow["plus"]["ratio"] is None
    del cases["her"]
    benchmark.write_text(json.dumps({"scene": "FetchPushLabyrinth", "cases": cases}))
    done = subprocess.run([sys.executable, str(EXPERIMENTS / "wall_clock.py"), "--benchmark", str(benchmark),
                           "--group", "paper", str(paper)], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode != 0 and "has no case her" in done.stderr
    done = subprocess.run([sys.executable, str(EXPERIMENTS / "wall_clock.py"), "--benchmark", str(benchmark),
                           "--group", "paper", str(tmp_path / "missing")], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 2 and "missing does not exist" in done.stderr and "Traceback" not in done.stderr


def test_chgg_batch_choice_scores_a_runs_own_replay_both_ways_of_reading_d(tmp_path):
    run_dir = tmp_path / "FetchPickNoObstacle-ghgg-s0"
    config = TrainConfig(scene="FetchPickNoObstacle", method="ghgg", iterations=2, seed=0, episodes_per_iteration=2,
                         rollout_batch=2, warmup_steps=0, updates_per_episode=2, target_update_every=2,
                         eval_episodes=2, agent=AgentConfig(hidden_size=16, batch_size=8))
    TrainingRun.create(config, run_dir, sim_threads=1).run(progress=False)
    out = tmp_path / "choice.jsonl"
    rows = [json.loads(line) for line in study("chgg_batch_choice.py", run_dir, 2, "--updates", 3,
                                               "--out", out).splitlines()]
    assert [json.loads(line) for line in out.read_text().splitlines()] == rows
    assert [(row["iteration"], row["D"]) for row in rows] == [(2, "all pairs"), (2, "finite pairs")]
    for row in rows:
        assert row["lambda"] >= 0 and row["D_m"] >= 0
        for key in ("chosen_is_most_diverse", "chosen_is_nearest", "rewarded_share_drawn", "rewarded_share_chosen",
                    "raised_share_drawn", "raised_share_chosen"):
            assert 0 <= row[key] <= 1, key
        if row["lambda"] == 0:  # no weight on proximity: the most diverse batch is the one taken
            assert row["chosen_is_most_diverse"] == 1.0


@pytest.fixture(scope="module")
def ldhgg_pick_run(tmp_path_factory):
    """Two tiny LD-HGG iterations on FetchPickObstacle that keep every iteration's replay."""
    run_dir = tmp_path_factory.mktemp("ldhgg") / "FetchPickObstacle-ldhgg-s0"
    config = TrainConfig(scene="FetchPickObstacle", method="ldhgg", iterations=2, seed=0, episodes_per_iteration=4,
                         rollout_batch=2, warmup_steps=0, updates_per_episode=2, target_update_every=2,
                         eval_episodes=2, agent=AgentConfig(hidden_size=16, batch_size=8),
                         curriculum=CurriculumConfig(pool_size=6, max_dis_samples=20, min_object_motion=0.0,
                                                     learned_distance=LearnedDistanceConfig(updates=3)))
    TrainingRun.create(config, run_dir, sim_threads=1).run(progress=False)
    return run_dir


def test_learned_distance_data_refits_on_the_pool_the_run_matched_with(ldhgg_pick_run, tmp_path):
    sys.path.insert(0, str(EXPERIMENTS))
    try:
        from learned_distance_data import over_the_obstacles, replayed_pools
    finally:
        sys.path.remove(str(EXPERIMENTS))
    saved = read_arrays(newest_checkpoint(ldhgg_pick_run)[0] / "curriculum.npz")  # the pool after iteration 2
    (iteration, curriculum), = replayed_pools(ldhgg_pick_run, [3])
    assert iteration == 3 and curriculum.metric.fitted
    np.testing.assert_array_equal(curriculum.pool.trajectories, saved["pool.trajectories"])
    scene = curriculum.scene
    wall_top = max(o.center[2] + o.half_size[2] for o in scene.obstacles)
    paths = np.full((2, 3, 3), scene.object_start.center)
    paths[0, 1, 2] = wall_top + 0.01
    assert over_the_obstacles(paths, scene) == 0.5
    out = tmp_path / "data"
    study("learned_distance_data.py", ldhgg_pick_run, "--iterations", "2,3,9", "--view", "side", "--out", out)
    result = json.loads((out / "FetchPickObstacle_side.json").read_text())
    assert [row["iteration"] for row in result["rows"]] == [2, 3]  # 9: past the replay, skipped
    for row in result["rows"]:
        assert -1 <= row["agreement_with_graph"] <= 1 and 0 <= row["first_runs_goals_raised"] <= 1
        assert row["first_runs_goal_z_median"] > 0.3
    assert (out / "FetchPickObstacle_side.png").read_bytes()[:4] == b"\x89PNG"


def test_ldhgg_frontier_probe_matches_with_each_bonus(ldhgg_pick_run):
    rows = [json.loads(line) for line in study("ldhgg_frontier_probe.py", ldhgg_pick_run, "--tasks", 3).splitlines()]
    assert [(row["bonus"], row["k"], row["beta"]) for row in rows] == [
        (where, k, beta) for where in ("anywhere", "in the field") for k in (10, 30)
        for beta in (0.0, 1.0, 2.0, 4.0, 8.0)]
    assert len({json.dumps({key: row[key] for key in ("goals_raised", "goal_z_median", "goal_y_median")})
                for row in rows if row["beta"] == 0.0}) == 1  # no bonus: one matching, whatever the bonus's kind
    assert all(0 <= row["goals_raised"] <= 1 and row["iteration"] == 2 for row in rows)
