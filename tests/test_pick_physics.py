"""Grasping physics on the three pick scenes: a scripted pick-and-place must lift, carry and place the block."""

from __future__ import annotations

import numpy as np
import pytest

from ghgg.scenes import SCENES
from ghgg.scripted import OPEN, Phase, PickAndPlace
from ghgg.sim import FetchBatch

SEEDS = list(range(10))


def scripted_episodes(name: str, *, grasp: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the scripted controller on 10 seeded resets; returns (block path [T+1, N, 3], goals [N, 3], success [N])."""
    scene = SCENES[name]
    batch = FetchBatch(scene, len(SEEDS))
    obs = batch.reset(seed=SEEDS)
    controller = PickAndPlace(scene, len(SEEDS))
    path = [obs["achieved_goal"]]
    for _ in range(scene.max_episode_steps):
        action = controller(obs["observation"], obs["desired_goal"])
        if not grasp:
            action[:, 3] = OPEN
        result = batch.step(action)
        obs = result.observation
        path.append(obs["achieved_goal"])
    return np.array(path), obs["desired_goal"], result.success


def inside_obstacles(scene, points: np.ndarray, tolerance: float = 0.003) -> np.ndarray:
    """Whether block centres [..., 3] lie deeper than `tolerance` inside an obstacle grown by the block's half-size."""
    grow = scene.object_half_size - tolerance
    return np.any([box.contains(points, margin=grow) for box in scene.obstacles], axis=0)


@pytest.mark.parametrize("name", ["FetchPickNoObstacle", "FetchPickObstacle", "FetchPickAndThrow"])
def test_scripted_pick_and_place_succeeds(name):
    scene = SCENES[name]
    path, goals, success = scripted_episodes(name)
    assert success.sum() >= 8, f"{success.sum()}/10 placed; final distances " \
                               f"{np.linalg.norm(path[-1] - goals, axis=1).round(3)}"
    lifted = path[..., 2].max(axis=0) - path[0, :, 2]
    assert np.all(lifted[success] > 0.15), f"placed without being lifted: {lifted.round(3)}"
    if scene.obstacles:
        assert not inside_obstacles(scene, path).any(), "the block passed into an obstacle"
    if name == "FetchPickObstacle":
        # The wall stands between start and goal: every placed block crossed it above its top.
        wall = scene.obstacles[0]
        crossing = (path[..., 1] > wall.low[1]) & (path[..., 1] < wall.high[1])
        assert np.all(path[..., 2][crossing] > wall.high[2] + scene.object_half_size - 0.003)
    if name == "FetchPickAndThrow":
        # Placed blocks rest on the second table inside their goal's bin, not on a bin wall.
        placed = path[-1, success]
        assert np.all(np.abs(placed[:, 2] - (0.40 + scene.object_half_size)) < 0.005)
        assert np.all(np.abs(placed[:, 1] - goals[success, 1]) < 0.085 - scene.object_half_size)


def test_the_block_is_carried_by_the_grasp_not_pushed():
    """Without closing the fingers the same script cannot lift the block: success comes from the grasp."""
    path, _, success = scripted_episodes("FetchPickNoObstacle", grasp=False)
    assert success.sum() == 0
    assert np.all(path[..., 2].max(axis=0) - path[0, :, 2] < 0.1), "the block rose without a grasp"


def test_scripted_phases_run_in_order():
    scene = SCENES["FetchPickObstacle"]
    controller = PickAndPlace(scene, 1)
    batch = FetchBatch(scene, 1)
    obs = batch.reset(seed=[2])
    seen = [int(controller.phase[0])]
    for _ in range(scene.max_episode_steps):
        obs = batch.step(controller(obs["observation"], obs["desired_goal"])).observation
        if controller.phase[0] != seen[-1]:
            seen.append(int(controller.phase[0]))
    assert seen == [int(p) for p in Phase]
