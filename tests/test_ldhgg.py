"""LD-HGG: HGG's matching with a distance learned from the trajectories. It reads nothing of the obstacles, trains
in the loop, and resumes bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ghgg.core.curriculum import CurriculumConfig, Method
from ghgg.core.learned_distance import LearnedDistance, LearnedDistanceConfig
from ghgg.envs.scenes import SCENES
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig, apply_overrides
from ghgg.training.loop import Trainer

LABYRINTH = SCENES["FetchPushLabyrinth"]
TIMINGS = ("wall_s", "sim_s", "update_s", "eval_s", "curriculum_s")


@pytest.fixture(scope="module")
def tiny(small_config) -> TrainConfig:
    """tests/conftest.py's small_config as LD-HGG, with a small learned distance."""
    return dataclasses.replace(small_config, method="ldhgg", curriculum=CurriculumConfig(
        pool_size=6, max_dis_samples=50, min_object_motion=0.0,  # every trajectory is kept: the distance trains
        learned_distance=LearnedDistanceConfig(hidden_size=16, updates=5, batch_size=32)))


def rows_of(trainer: Trainer) -> list[dict]:
    rows = []
    while trainer.iteration < trainer.config.iterations:
        rows.append({k: str(v) for k, v in trainer.run_iteration().row.items() if k not in TIMINGS})  # nan == nan
    return rows


def test_the_method_is_an_ordinary_setting():
    config = apply_overrides(TrainConfig(), ["method=ldhgg", "curriculum.learned_distance.updates=7"])
    assert config.method is Method.LDHGG and config.curriculum.learned_distance.updates == 7


def test_ldhgg_gives_the_same_run_when_the_curriculum_cannot_see_the_obstacles(tiny):
    seen = Trainer(tiny, LABYRINTH, sim_threads=1)
    assert isinstance(seen.curriculum.metric, LearnedDistance)
    hidden = Trainer(tiny, LABYRINTH, sim_threads=1)
    hidden.curriculum.scene = LABYRINTH.replace(obstacles=())  # the simulator keeps its walls
    assert rows_of(seen) == rows_of(hidden)
    for key, value in seen.curriculum.state_dict().items():
        np.testing.assert_array_equal(hidden.curriculum.state_dict()[key], value, err_msg=key)
    assert np.isfinite(seen.curriculum.metric.last_loss)  # it trained


def test_a_resumed_ldhgg_run_continues_bit_for_bit(make_run, tiny, tmp_path):
    make_run("full", tiny, scene=LABYRINTH, sim_threads=1)
    make_run("cut", tiny, scene=LABYRINTH, sim_threads=1, iterations=2)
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
