"""What the tests share, as fixtures (test modules never import one another): the training settings of tiny runs
(`tiny_scene`, `tiny_config`, `tiny_overrides`, `small_config`), `make_run` (a real tiny run in tmp_path),
`fake_run` (a run directory written by hand) and `agent_state` (a small compiled agent); and two settings of the
session that make it faster without changing what any test runs."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import shutil
import tempfile
import weakref
from pathlib import Path

import jax  # first: the compilation cache below is for the processes the tests start, not for this one
import numpy as np
import pytest

from ghgg.core.agent import AgentConfig, AgentState, init_agent, update_normalizers
from ghgg.core.curriculum import CurriculumConfig
from ghgg.core.replay import ReplayConfig
from ghgg.envs.scenes import SCENES, Scene, scene_to_dict
from ghgg.runs.recorder import TrainingRun
from ghgg.runs.rundir import PROGRESS_COLUMNS
from ghgg.training.config import TrainConfig

# ------------------------------------------------------------------------------------------ the session's settings
#
# tmp_path in memory. The runs the tests train, kill and resume sync every file they save (a few thousand fsyncs a
# session, milliseconds each on a disk). On tmpfs the same calls return at once; the code under test is the same.
# Where /dev/shm is missing or small (some containers give it 64 MB) the default place stays; PYTEST_DEBUG_TEMPROOT
# (pytest's own setting) set by the user wins.
SHM = Path("/dev/shm")
if "PYTEST_DEBUG_TEMPROOT" not in os.environ and SHM.is_dir() and os.access(SHM, os.W_OK) and \
        shutil.disk_usage(SHM).free >= 4 * 2**30:
    os.environ["PYTEST_DEBUG_TEMPROOT"] = str(SHM)

# One JAX compilation cache for the processes the tests start (`ghgg train`, sweeps, studies, videos): each compiled
# the same agent programs again, seconds each. They inherit this environment and share a persistent cache in a
# fresh folder of the session, removed at its end; this process compiles each program once in memory anyway (JAX
# read its environment at the import above). An executable read from the cache is the one XLA compiled: seeded
# results are bit for bit the same. Only programs of 0.2 s or more are kept (a few dozen files); eviction is on, with
# a size no session reaches, for its file lock: the processes write and read the folder at once, and JAX reads and
# writes unlocked without it. A process the tests kill while it writes an entry leaves it cut short; JAX then
# compiles again and warns, a warning the filter keeps off the stderr that tests read. A cache the user set
# (JAX_COMPILATION_CACHE_DIR) is left alone; the folder is made when pytest starts, not on importing this file.
OWN_CACHE: str | None = None


def pytest_configure(config):
    global OWN_CACHE
    if "JAX_COMPILATION_CACHE_DIR" not in os.environ:
        OWN_CACHE = tempfile.mkdtemp(prefix="ghgg-tests-jax-cache-")
        os.environ.update({
            "JAX_COMPILATION_CACHE_DIR": OWN_CACHE, "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0.2",
            "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES": "0", "JAX_COMPILATION_CACHE_MAX_SIZE": str(2**40),
            "PYTHONWARNINGS": ",".join(filter(None, [
                os.environ.get("PYTHONWARNINGS"),
                "ignore:Error reading persistent compilation cache entry:UserWarning"]))})


def pytest_unconfigure(config):
    if OWN_CACHE is not None:
        shutil.rmtree(OWN_CACHE, ignore_errors=True)


# ------------------------------------------------------------------------------------------ tiny training runs

@pytest.fixture(scope="session")
def tiny_scene() -> Scene:
    """FetchPushLabyrinth with 10-step episodes."""
    return SCENES["FetchPushLabyrinth"].replace(max_episode_steps=10)


@pytest.fixture(scope="session")
def tiny_config() -> TrainConfig:
    """A G-HGG run of seconds on tiny_scene: 4 iterations of 2 episodes, updates from the first iteration on, a
    replay buffer of 3 episodes (it wraps, and old replay files are deleted, from iteration 3 on), the obstacle
    graph on a 14 x 19 x 3 lattice."""
    return TrainConfig(
        scene="FetchPushLabyrinth", method="ghgg", iterations=4, seed=3, episodes_per_iteration=2, rollout_batch=2,
        updates_per_episode=2, target_update_every=2, warmup_steps=20, eval_episodes=1,
        normalizer_samples_per_episode=8, agent=AgentConfig(hidden_size=8, hidden_layers=1, batch_size=4),
        replay=ReplayConfig(capacity_episodes=3),
        curriculum=CurriculumConfig(pool_size=4, max_dis_samples=10, graph_shape=(14, 19, 3)),
    )


@pytest.fixture(scope="session")
def small_config() -> TrainConfig:
    """A small but complete run: every stage of the loop (warm-up, updates, curriculum, evaluation, checkpoint),
    4 iterations of 4 episodes of FetchPushLabyrinth's own 100 steps; the replay buffer of 6 episodes wraps."""
    return TrainConfig(
        scene="FetchPushLabyrinth", method="ghgg", iterations=4, seed=3, episodes_per_iteration=4, rollout_batch=2,
        updates_per_episode=5, target_update_every=5, warmup_steps=500, eval_episodes=3,
        normalizer_samples_per_episode=32, agent=AgentConfig(hidden_size=32, batch_size=16),
        replay=ReplayConfig(capacity_episodes=6),
        curriculum=CurriculumConfig(pool_size=6, max_dis_samples=50, graph_shape=(14, 19, 3)),
    )


@pytest.fixture(scope="session")
def tiny_overrides() -> tuple[str, ...]:
    """`ghgg train` overrides of an iteration in about a second (with a scene's own episodes)."""
    return ("episodes_per_iteration=2", "rollout_batch=2", "warmup_steps=0", "eval_episodes=1",
            "updates_per_episode=1", "target_update_every=1", "agent.hidden_size=8", "agent.hidden_layers=1",
            "agent.batch_size=4", "replay.capacity_episodes=4")


@pytest.fixture
def make_run(tmp_path, tiny_config, tiny_scene):
    """make_run(name="run", config=None, *, scene=None, run=True, sim_threads=2, **changes) -> TrainingRun.

    A TrainingRun created in tmp_path / name (a path of its own where name is absolute) with `config` changed by
    `changes` (TrainConfig fields): tiny_config on tiny_scene by default; a config given trains on its own scene
    unless `scene` names one. With run=True (the default) it is run to the end and closed; otherwise it is returned
    open, and closed at the end of the test if still open (one the test dropped goes as it would without)."""
    made = []

    def make(name="run", config: TrainConfig | None = None, *, scene: Scene | None = None, run: bool = True,
             sim_threads: int = 2, **changes) -> TrainingRun:
        if config is None:
            config, scene = tiny_config, tiny_scene if scene is None else scene
        config = dataclasses.replace(config, **changes) if changes else config
        training_run = TrainingRun.create(config, tmp_path / name, scene=scene, sim_threads=sim_threads)
        if run:
            training_run.run(progress=False)
            training_run.close()
        else:
            made.append(weakref.ref(training_run))
        return training_run

    yield make
    for reference in made:
        if (training_run := reference()) is not None:
            training_run.close()


# ------------------------------------------------------------------------------------------------ an agent

AGENT_DIMS = (7, 3, 4)  # observation, goal and action sizes: small keeps compile times short
AGENT_CONFIG = AgentConfig(hidden_size=64, batch_size=32)


@pytest.fixture(scope="session")
def agent_state() -> AgentState:
    """init_agent(key 0) of AGENT_DIMS and AGENT_CONFIG with non-trivial normalisers (500 observations of mean 2
    and std 3, goals of mean -1 and std 0.5), so every code path sees them; compiled once for the session."""
    state = init_agent(jax.random.key(0), *AGENT_DIMS, AGENT_CONFIG)
    rng = np.random.default_rng(0)
    obs = rng.normal(loc=2.0, scale=3.0, size=(500, AGENT_DIMS[0])).astype(np.float32)
    goal = rng.normal(loc=-1.0, scale=0.5, size=(500, AGENT_DIMS[1])).astype(np.float32)
    return update_normalizers(state, obs, goal)


# ------------------------------------------------------------------------------------ run directories by hand

FAKE_RUN_EPISODES = 4  # episodes per iteration in fake_run's goal files


@pytest.fixture(scope="session")
def fake_run():
    """fake_run(root, name, success, *, method, seed, stop, scene, goals, progress, preset, close): a run directory
    written by hand, no training: config.json, progress.csv (test_success = `success`, goals_stopped = `stop` from
    iteration `stop` on, close_fraction = `close` or 0) and, with `goals`, goals/NNNNNN.npz whose exploration goals
    of iteration i lie at x = 1.1 + 0.01 i (so a picture's points tell their iteration), FAKE_RUN_EPISODES = 4 an
    iteration."""
    return _fake_run


def _fake_run(root, name, success, *, method="ghgg", seed=0, stop=0, scene="FetchPushLabyrinth", goals=False,
              progress=True, preset="paper", close=None):
    run_dir = root / name
    (run_dir / "goals").mkdir(parents=True)
    (run_dir / "config.json").write_text(json.dumps({
        "ghgg_version": "0.1.0",
        "config": {"scene": scene, "method": method, "seed": seed, "iterations": len(success), "preset": preset},
        "scene_definition": scene_to_dict(SCENES[scene])}))
    if progress:
        with open(run_dir / "progress.csv", "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(PROGRESS_COLUMNS)
            for iteration, value in enumerate(success, start=1):
                row = dict.fromkeys(PROGRESS_COLUMNS, 0)
                row.update(iteration=iteration, test_success=value, goals_stopped=stop if stop and iteration >= stop
                           else 0, close_fraction=0 if close is None else close[iteration - 1])
                writer.writerow([row[c] for c in PROGRESS_COLUMNS])
    if goals:
        k = FAKE_RUN_EPISODES
        rng = np.random.default_rng(seed)
        scene_ = SCENES[scene]
        for iteration in range(1, len(success) + 1):
            targets = scene_.goal.sample(rng, k)
            exploration = targets.copy() if method == "her" or (stop and iteration > stop) else \
                np.column_stack([np.full(k, 1.1 + 0.01 * iteration), np.linspace(0.6, 0.9, k), np.full(k, 0.425)])
            np.savez(run_dir / "goals" / f"{iteration:06d}.npz", target_goals=targets, exploration_goals=exploration,
                     object_starts=scene_.sample_object_starts(rng, k), achieved_final=exploration,
                     stopped=np.array(method == "her" or bool(stop and iteration >= stop)))
    return run_dir
