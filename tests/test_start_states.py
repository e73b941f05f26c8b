"""The paper scenes start as the authors' do: the fingertips on the table at the object-start centre."""

from __future__ import annotations

import numpy as np
import pytest

from ghgg.envs.scenes import SCENES, TABLE_TOP_Z
from ghgg.envs.sim import FetchBatch

# Grip site at reset, measured by running the authors' scene files (mbrucker07/gym@0e011cf) under mujoco 2.2.
# A copy of scenes.AUTHORS_START on purpose: these measurements are the specification the simulated reset is
# held to, so an edit of the scene data cannot move both.
AUTHORS_GRIP_AT_RESET = {
    "FetchPushLabyrinth": (1.2023, 0.9373, 0.4162),
    "FetchPickObstacle": (1.3009, 0.9480, 0.4163),
    "FetchPickNoObstacle": (1.3009, 0.9480, 0.4163),
    "FetchPickAndThrow": (1.3012, 0.7499, 0.4163),
}
RESETS = 400


@pytest.mark.parametrize("name", sorted(AUTHORS_GRIP_AT_RESET))
def test_gripper_starts_where_the_authors_gripper_starts(name):
    scene = SCENES[name]
    batch = FetchBatch(scene, 3)
    obs = batch.reset(seed=0)
    grip = obs["observation"][:, 0:3]
    assert np.abs(grip - AUTHORS_GRIP_AT_RESET[name]).max() < 0.003, grip
    # The object-start distribution is centred under the gripper, with no minimum distance to it.
    np.testing.assert_allclose(scene.object_start.center[:2], grip[0, :2], atol=0.001)
    assert scene.object_start.half_size[:2] == (0.06, 0.06) and scene.object_min_gripper_distance == 0.0


@pytest.mark.parametrize("name", ["FetchPushLabyrinth", "FetchPickObstacle", "FetchPickAndThrow"])
def test_overlapping_starts_are_as_frequent_as_the_authors_and_push_the_cube_out_gently(name):
    scene = SCENES[name]
    batch = FetchBatch(scene, RESETS)
    start = batch.reset(seed=1)["achieved_goal"]
    overlapping = batch.object_robot_penetration() > 0.002
    # The authors' files give 36-57 % of resets with the cube over 2 mm inside the fingers or palm (measured 43 %).
    assert 0.36 <= overlapping.mean() <= 0.57, overlapping.mean()
    path = np.stack([batch.step(np.zeros((RESETS, 4))).observation["achieved_goal"] for _ in range(10)])
    moved = np.linalg.norm(path - start, axis=-1).max(axis=0)
    assert np.median(moved[overlapping]) > 0.002, "the overlap is resolved by pushing the cube out"
    assert moved.max() < 0.12, f"a cube was launched {moved.max():.3f} m"
    assert path[..., 2].max() < start[:, 2].max() + 0.01, "a cube was lifted"
    table = scene.tables[0]
    on_table = np.all((path[-1, :, :2] > table.low[:2]) & (path[-1, :, :2] < table.high[:2]), axis=-1)
    assert on_table.all() and path[-1, :, 2].min() > TABLE_TOP_Z, "a cube left the table"
    assert np.all(np.linalg.norm(path[-1] - path[-2], axis=-1) < 1e-3), "every cube has come to rest"


def test_overlapping_starts_are_the_same_in_a_batch_and_alone():
    scene = SCENES["FetchPickObstacle"]
    probe = FetchBatch(scene, 40)
    probe.reset(seed=[[3, i] for i in range(40)])
    seeds = np.flatnonzero(probe.object_robot_penetration() > 0.005)[:4]
    assert len(seeds) == 4
    batch = FetchBatch(scene, 4)
    singles = [FetchBatch(scene, 1, nthread=1) for _ in seeds]
    obs = batch.reset(seed=[[3, int(i)] for i in seeds])
    alone = [s.reset(seed=[[3, int(i)]]) for s, i in zip(singles, seeds)]
    np.testing.assert_array_equal(obs["observation"], np.concatenate([o["observation"] for o in alone]))
    for _ in range(5):
        result = batch.step(np.zeros((4, 4)))
        alone = [s.step(np.zeros((1, 4))) for s in singles]
    np.testing.assert_array_equal(result.observation["observation"],
                                  np.concatenate([r.observation["observation"] for r in alone]))
