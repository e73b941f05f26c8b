"""Numbers the README states that a command can produce, produced again: they cannot go stale unnoticed."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ghgg.envs import scripted
from ghgg.envs.scenes import SCENES, GripperMode, Scene
from ghgg.envs.sim import FetchBatch
from ghgg.training.rollout import EVAL_SEED

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def scripted_successes(scene: Scene, episodes: int, seed: int) -> int:
    """Successes of the scripted policy on the test episodes `ghgg video --policy scripted` runs (object starts,
    then goals, from default_rng(seed)), simulated as one batch instead of one by one."""
    rng = np.random.default_rng(seed)
    starts, goals = scene.sample_object_starts(rng, episodes), scene.goal.sample(rng, episodes)
    batch = FetchBatch(scene, episodes, nthread=1)
    obs = batch.reset(object_positions=starts, goals=goals)
    controller = (scripted.Push if scene.gripper is GripperMode.BLOCKED else scripted.PickAndPlace)(scene, episodes)
    for _ in range(scene.max_episode_steps):
        result = batch.step(controller(obs["observation"], obs["desired_goal"]))
        obs = result.observation
    return int(result.success.sum())


def stated_scripted_successes() -> dict[str, int]:
    sentence = re.search(r"--episodes 20 --seed 12345` it succeeds in (.*?) of 20", README, re.S)
    assert sentence, "README: the scripted policy's success counts are gone"
    return {name: int(count) for name, count in re.findall(r"(Fetch\w+) (\d+)", sentence.group(1))}


def test_the_readme_states_the_scripted_successes_of_every_built_in_scene():
    assert EVAL_SEED == 12345  # `ghgg video`'s default tasks are those the sentence names
    assert sorted(stated_scripted_successes()) == sorted(SCENES)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_the_scripted_policy_succeeds_as_often_as_the_readme_says(name):
    assert scripted_successes(SCENES[name], 20, 12345) == stated_scripted_successes()[name]
