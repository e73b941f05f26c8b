"""LD-HGG: HGG's matching with a distance learned from the trajectories. It reads nothing of the obstacles, trains
in the loop, and resumes bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np

from ghgg.core.agent import AgentConfig
from ghgg.core.curriculum import CurriculumConfig, Method
from ghgg.core.learned_distance import LearnedDistance, LearnedDistanceConfig
from ghgg.core.replay import ReplayConfig
from ghgg.envs.scenes import SCENES
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig, apply_overrides
from ghgg.training.loop import Trainer

LABYRINTH = SCENES["FetchPushLabyrinth"]
TINY = TrainConfig(
    scene="FetchPushLabyrinth", method="ldhgg", iterations=4, seed=3, episodes_per_iteration=4, rollout_batch=2,
    updates_per_episode=5, target_update_every=5, warmup_steps=500, eval_episodes=3,
    normalizer_samples_per_episode=32, agent=AgentConfig(hidden_size=32, batch_size=16),
    replay=ReplayConfig(capacity_episodes=6), curriculum=CurriculumConfig(
        pool_size=6, max_dis_samples=50, min_object_motion=0.0,  # every trajectory is kept: the distance trains
        learned_distance=LearnedDistanceConfig(hidden_size=16, updates=5, batch_size=32)))
TIMINGS = ("wall_s", "sim_s", "update_s", "eval_s", "curriculum_s")


def rows_of(trainer: Trainer) -> list[dict]:
    rows = []
    while trainer.iteration < trainer.config.iterations:
        rows.append({k: str(v) for k, v in trainer.run_iteration().row.items() if k not in TIMINGS})  # nan == nan
    return rows


def test_the_method_is_an_ordinary_setting():
    config = apply_overrides(TrainConfig(), ["method=ldhgg", "curriculum.learned_distance.updates=7"])
    assert config.method is Method.LDHGG and config.curriculum.learned_distance.updates == 7


def test_ldhgg_gives_the_same_run_when_the_curriculum_cannot_see_the_obstacles():
    seen = Trainer(TINY, LABYRINTH, sim_threads=1)
    assert isinstance(seen.curriculum.metric, LearnedDistance)
    hidden = Trainer(TINY, LABYRINTH, sim_threads=1)
    hidden.curriculum.scene = LABYRINTH.replace(obstacles=())  # the simulator keeps its walls
    assert rows_of(seen) == rows_of(hidden)
    for key, value in seen.curriculum.state_dict().items():
        np.testing.assert_array_equal(hidden.curriculum.state_dict()[key], value, err_msg=key)
    assert np.isfinite(seen.curriculum.metric.last_loss)  # it trained


def test_a_resumed_ldhgg_run_continues_bit_for_bit(tmp_path):
    TrainingRun.create(TINY, tmp_path / "full", scene=LABYRINTH, sim_threads=1).run(progress=False)
    TrainingRun.create(dataclasses.replace(TINY, iterations=2), tmp_path / "cut", scene=LABYRINTH,
                       sim_threads=1).run(progress=False)
    resumed = TrainingRun.resume(tmp_path / "cut", iterations=4, sim_threads=1)
    resumed.run(progress=False)
    resumed.close()
    full_rows = (tmp_path / "full" / "progress.csv").read_text().splitlines()
    cut_rows = (tmp_path / "cut" / "progress.csv").read_text().splitlines()
    timing = [i for i, name in enumerate(full_rows[0].split(",")) if name in TIMINGS]
    strip = lambda line: [v for i, v in enumerate(line.split(",")) if i not in timing]  # noqa: E731
    assert [strip(line) for line in cut_rows] == [strip(line) for line in full_rows]
    full = np.load(tmp_path / "full" / "checkpoint" / "curriculum.npz")
    cut = np.load(tmp_path / "cut" / "checkpoint" / "curriculum.npz")
    assert any(key.startswith("metric.") for key in full.files)
    for key in full.files:
        np.testing.assert_array_equal(cut[key], full[key], err_msg=key)
