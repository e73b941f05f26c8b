"""Grasping physics on the three pick scenes: a scripted pick-and-place must lift, carry and place the block,
and throw it into the near bins of FetchPickAndThrow, whose MuJoCo 2.x weld keeps the arm from carrying it there.
With this MuJoCo's weld (MUJOCO3_THROW) the arm reaches over the bins: the script carries the block into all eight."""

from __future__ import annotations

import numpy as np
import pytest

from ghgg.envs.scenes import SCENES, GripperWeld, Scene, shoulder_distance
from ghgg.envs.scripted import OPEN, Phase, PickAndPlace
from ghgg.envs.sim import FetchBatch

SEEDS = list(range(10))
THROW = SCENES["FetchPickAndThrow"]
MUJOCO3_THROW = THROW.replace(gripper_weld=GripperWeld.MUJOCO3)
FIRST_WALL_X = 1.56  # FetchPickAndThrow's wall before the near row of bins


def scripted_episodes(scene: Scene, *, grasp: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the scripted controller on 10 seeded resets; returns (block path [T+1, N, 3], goals [N, 3], success [N])."""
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


@pytest.mark.parametrize("scene", [SCENES["FetchPickNoObstacle"], SCENES["FetchPickObstacle"], MUJOCO3_THROW],
                         ids=["FetchPickNoObstacle", "FetchPickObstacle", "FetchPickAndThrow-mujoco3"])
def test_scripted_pick_and_place_succeeds(scene):
    path, goals, success = scripted_episodes(scene)
    assert success.sum() >= 8, f"{success.sum()}/10 placed; final distances " \
                               f"{np.linalg.norm(path[-1] - goals, axis=1).round(3)}"
    lifted = path[..., 2].max(axis=0) - path[0, :, 2]
    assert np.all(lifted[success] > 0.15), f"placed without being lifted: {lifted.round(3)}"
    if scene.obstacles:
        assert not inside_obstacles(scene, path).any(), "the block passed into an obstacle"
    if scene.name == "FetchPickObstacle":
        # The wall stands between start and goal: every placed block crossed it above its top.
        wall = scene.obstacles[0]
        crossing = (path[..., 1] > wall.low[1]) & (path[..., 1] < wall.high[1])
        assert np.all(path[..., 2][crossing] > wall.high[2] + scene.object_half_size - 0.003)
    if scene.name == "FetchPickAndThrow":
        # Placed blocks rest on the second table inside their goal's bin, not on a bin wall.
        placed = path[-1, success]
        assert np.all(np.abs(placed[:, 2] - (0.40 + scene.object_half_size)) < 0.005)
        assert np.all(np.abs(placed[:, 1] - goals[success, 1]) < 0.085 - scene.object_half_size)


def test_the_block_is_carried_by_the_grasp_not_pushed():
    """Without closing the fingers the same script cannot lift the block: success comes from the grasp."""
    path, _, success = scripted_episodes(SCENES["FetchPickNoObstacle"], grasp=False)
    assert success.sum() == 0
    assert np.all(path[..., 2].max(axis=0) - path[0, :, 2] < 0.1), "the block rose without a grasp"


def test_scripted_throw_fills_the_near_bins():
    """Under the scene's MuJoCo 2.x weld the arm stops short of the first wall: the script throws the block in."""
    scene = THROW
    assert scene.physics.gripper_weld is GripperWeld.MUJOCO2
    points = np.asarray(scene.goal.points)
    near = points[points[:, 0] < 1.7]
    goals = near[np.arange(len(SEEDS)) % len(near)]
    batch = FetchBatch(scene, len(SEEDS))
    obs = batch.reset(seed=SEEDS, goals=goals)
    controller = PickAndPlace(scene, len(SEEDS))
    path, let_go_x = [obs["achieved_goal"]], np.full(len(SEEDS), np.nan)
    for _ in range(scene.max_episode_steps):
        result = batch.step(controller(obs["observation"], obs["desired_goal"]))
        obs = result.observation
        path.append(obs["achieved_goal"])
        opened = (controller.phase == Phase.THROWN) & np.isnan(let_go_x)
        let_go_x[opened] = obs["observation"][opened, 0]
    path, success = np.array(path), result.success
    assert success.sum() >= 8, f"{success.sum()}/10 thrown into their bins; final blocks {path[-1].round(3)}"
    # Thrown, not carried: every success let go well before the first wall (the arm stops at x 1.50-1.55).
    assert np.all(let_go_x[success] < FIRST_WALL_X - 0.1), f"let go at x {let_go_x.round(3)}"
    assert not inside_obstacles(scene, path).any(), "the block passed into an obstacle"
    placed = path[-1, success]
    assert np.all(np.abs(placed[:, 2] - (0.40 + scene.object_half_size)) < 0.005)


def test_with_this_mujocos_weld_no_bin_of_fetch_pick_and_throw_gets_a_throw():
    """This MuJoCo's tipping gripper drops the block into the far bins from its reach limit (the carry)."""
    farthest = shoulder_distance(np.asarray(THROW.goal.points)).max()
    assert PickAndPlace(MUJOCO3_THROW, 1).throw_beyond > farthest > PickAndPlace(THROW, 1).throw_beyond


CARRY_PHASES = [Phase.RAISE, Phase.ABOVE, Phase.DESCEND, Phase.CLOSE, Phase.LIFT, Phase.CARRY, Phase.LOWER,
                Phase.RELEASE]
THROW_PHASES = CARRY_PHASES[:5] + [Phase.WINDUP, Phase.SWING, Phase.THROWN]


@pytest.mark.parametrize("scene, seed, goal, phases", [
    (SCENES["FetchPickObstacle"], 2, None, CARRY_PHASES),
    (THROW, 0, (1.6375, 0.6625, 0.4), THROW_PHASES),
], ids=["carry", "throw"])
def test_scripted_phases_run_in_order(scene, seed, goal, phases):
    assert set(CARRY_PHASES) | set(THROW_PHASES) == set(Phase), "a phase on neither path"
    controller = PickAndPlace(scene, 1)
    batch = FetchBatch(scene, 1)
    obs = batch.reset(seed=[seed], goals=None if goal is None else np.array([goal]))
    seen = [int(controller.phase[0])]
    for _ in range(scene.max_episode_steps):
        obs = batch.step(controller(obs["observation"], obs["desired_goal"])).observation
        if controller.phase[0] != seen[-1]:
            seen.append(int(controller.phase[0]))
    assert seen == [int(p) for p in phases]
