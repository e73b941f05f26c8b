"""One run's matching redone under each metric: which exploration goals HGG's and G-HGG's cost would pick from the
same pool of achieved trajectories and the same critic.

    ghgg diagnose matching RUN_DIR [--tasks 50] [--seed 0]

:func:`compare_matching` reads the run's newest complete checkpoint (the agent and the trajectory pool; nothing
unpickled, a running run's directory can be read), draws target tasks from the scene, and matches them, with and
without the value term, under: an LD-HGG run's own learned distance (first; only for such a run); the Euclidean
distance (HGG); the scene's graph (G-HGG) with each off-field rule; the same field in layers 4 times closer; the
field of the authors' earlier DistanceMesh (all on the scene's lattice with the authors' 26 neighbours, whatever the
run used); and the scene's graph and the one with 4 times closer layers, with edges up to 3 lattice steps
(`curriculum.graph_neighbourhood=3`); the scene's graph with the authors' field and the line of sight
(`curriculum.line_of_sight`); and the Euclidean distance between the lattice points that points and targets round
to, on both lattices. One row per matching: the goals' heights and the share of them at raised points, the mean
distance and value terms of the chosen points, the pool's share of trajectories that raise the block, and how much
cheaper the best raised point is than the best one at rest, for the mean target.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ghgg.analysis.diagnostics import GOAL_RAISED_BY as LIFTED  # a point this far above the rest height is raised
from ghgg.core import agent
from ghgg.core.curriculum import EuclideanMetric, GoalCurriculum, Method, make_metric, match_goals, trajectory_values
from ghgg.core.graph import ObstacleGraph, OutOfField
from ghgg.envs.scenes import Box, Scene
from ghgg.runs.checkpoint import read_arrays
from ghgg.runs.loading import load_agent
from ghgg.runs.rundir import newest_checkpoint

__all__ = ["LatticeRoundedEuclidean", "authors_mesh_scene", "compare_matching"]


def authors_mesh_scene(scene: Scene) -> Scene:
    """The scene with the field of the authors' earlier DistanceMesh (mbrucker07/Hindsight-Goal-Generation,
    envs/distance_mesh.py), the code of their "-mesh" runs: its top is z_max = m_y + h (the field's y centre, not
    its z centre, plus its z half-size)."""
    low = scene.field.low
    top = scene.field.center[1] + scene.field.half_size[2]
    high = np.array([scene.field.high[0], scene.field.high[1], top])
    return scene.replace(field=Box(center=tuple((low + high) / 2), half_size=tuple((high - low) / 2)))


class LatticeRoundedEuclidean:
    """The Euclidean distance between the lattice points that points and targets round to, as the graph maps them:
    what G-HGG's graph would be without obstacles and with exact paths. Within one lattice cell every point then
    costs the same, and the value term alone picks among them."""

    def __init__(self, scene: Scene, shape: tuple[int, int, int]) -> None:
        self.graph = ObstacleGraph(scene, shape=shape)
        self.positions = self.graph.vertex_positions.astype(np.float32)

    def distance(self, points: np.ndarray, targets: np.ndarray) -> np.ndarray:
        rounded = self.positions[self.graph.nearest_vertex(points)]
        return EuclideanMetric().distance(rounded, self.positions[self.graph.nearest_vertex(targets)])


def compare_matching(run_dir: str | Path, tasks: int = 50, seed: int = 0) -> Iterator[dict]:
    """The run's matching redone under each metric of the module docstring, with and without the value term: one
    row per matching (see the module docstring for what it gives).

    Args:
        tasks: target tasks matched (an iteration's episodes).
        seed: draws the target tasks and `estimate_max_dis`'s samples.
    """
    if not isinstance(tasks, int) or tasks < 1:
        raise ValueError(f"--tasks: expected an integer >= 1, found {tasks!r}")
    run_dir = Path(run_dir)
    config, scene, state, iteration = load_agent(run_dir)
    directory, _ = newest_checkpoint(run_dir)
    curriculum_state = read_arrays(directory / "curriculum.npz")
    rest_height = scene.object_start.center[2]
    gamma = config.agent.gamma

    def value_fn(obs: np.ndarray, goals: np.ndarray) -> np.ndarray:
        return np.asarray(agent.value(state, obs, goals))

    rng = np.random.default_rng(seed)
    object_starts = scene.sample_object_starts(rng, tasks)
    target_goals = scene.goal.sample(rng, tasks)

    obs_dim = curriculum_state["pool.initial_obs"].shape[1]
    # HER builds no metric; an LD-HGG run's learned distance is restored with its pool
    saved_method = Method.LDHGG if config.method is Method.LDHGG else Method.HER
    saved = GoalCurriculum(scene, saved_method, config.curriculum, obs_dim=obs_dim, gamma=gamma)
    saved.load_state_dict(curriculum_state)
    trajectories, initial_obs = saved.pool.padded(config.curriculum.pool_size)  # as the run's next matching sees them
    point_lifted = trajectories[..., 2] > rest_height + LIFTED  # [P, T+1]
    pool_lifted = float(np.mean(point_lifted.any(axis=1)))
    point_values = trajectory_values(trajectories, initial_obs, value_fn)  # [P, T+1]
    start_distance = np.linalg.norm(trajectories[:, None, 0] - object_starts[None], axis=-1)  # [P, K]

    fine = (*scene.graph_shape[:2], 4 * (scene.graph_shape[2] - 1) + 1)  # the same field in layers 4 times closer
    # The scene's lattice and the authors' 26 neighbours, whatever the run used.
    authors = {"graph_shape": None, "graph_neighbourhood": 1}
    wide = {"graph_shape": None, "out_of_field": OutOfField.AUTHORS, "graph_neighbourhood": 3}
    variants = [("euclidean", Method.HGG, {}, scene),
                ("graph", Method.GHGG, {**authors, "out_of_field": OutOfField.EXTEND}, scene),
                ("graph_authors_field", Method.GHGG, {**authors, "out_of_field": OutOfField.AUTHORS}, scene),
                (f"graph_{'x'.join(map(str, fine))}", Method.GHGG, {**authors, "graph_shape": fine}, scene),
                ("graph_authors_mesh", Method.GHGG, {**authors, "out_of_field": OutOfField.AUTHORS},
                 authors_mesh_scene(scene)),
                ("graph_neighbourhood3", Method.GHGG, wide, scene),
                (f"graph_{'x'.join(map(str, fine))}_neighbourhood3", Method.GHGG, {**wide, "graph_shape": fine}, scene),
                ("line_of_sight", Method.GHGG,
                 {**authors, "out_of_field": OutOfField.AUTHORS, "line_of_sight": True}, scene)]
    rounded = {"euclidean_rounded": LatticeRoundedEuclidean(scene, scene.graph_shape),
               f"euclidean_rounded_{'x'.join(map(str, fine))}": LatticeRoundedEuclidean(scene, fine)}
    variants += [(name, Method.HGG, {}, scene) for name in rounded]
    given = dict(rounded)
    if config.method is Method.LDHGG:  # the run's own learned distance, as its next matching would use it
        given["learned"] = saved.metric
        variants.insert(0, ("learned", Method.LDHGG, {}, scene))
    for name, method, changes, metric_scene in variants:
        curriculum_config = dataclasses.replace(config.curriculum, **changes)
        metric = given[name] if name in given else make_metric(metric_scene, method, curriculum_config)
        curriculum = GoalCurriculum(scene, method, curriculum_config, obs_dim=obs_dim, gamma=gamma, metric=metric)
        max_dis = curriculum.estimate_max_dis(np.random.default_rng(seed))
        point_distance = curriculum.metric.distance(trajectories, target_goals)  # [P, T+1, K]
        for with_value in (True, False):
            scale = max_dis * (1 - gamma) / curriculum_config.lipschitz if with_value else 0.0
            goals, matched, cost = match_goals(trajectories, initial_obs, object_starts, target_goals,
                                               metric=curriculum.metric, value_fn=value_fn, value_scale=scale,
                                               start_distance_weight=curriculum_config.start_distance_weight)
            distance = np.diagonal(curriculum.metric.distance(goals, target_goals))
            values = value_fn(initial_obs[matched], goals)
            heights = goals[:, 2]
            point_cost = (curriculum_config.start_distance_weight * start_distance[:, None, :] + point_distance
                          - scale * point_values[:, :, None])  # [P, T+1, K]
            best_lifted = np.where(point_lifted[..., None], point_cost, np.inf).min(axis=(0, 1))  # [K]
            best_resting = np.where(point_lifted[..., None], np.inf, point_cost).min(axis=(0, 1))
            yield {
                "run": str(run_dir), "iteration": iteration, "metric": name, "value_term": with_value,
                "max_dis": round(max_dis, 4), "pool_lifted_share": round(pool_lifted, 3),
                "goal_height_median": round(float(np.median(heights)), 4),
                "goal_height_p90": round(float(np.quantile(heights, 0.9)), 4),
                "goals_lifted_share": round(float(np.mean(heights > rest_height + LIFTED)), 3),
                "mean_distance": round(float(distance.mean()), 4),
                "mean_value_term": round(float(scale * values.mean()), 4),
                "mean_cost": round(float(cost.mean()), 4),
                # > 0: for the mean target, the best raised point costs less than the best point at rest
                "lift_advantage": round(float(np.mean(best_resting - best_lifted)), 4)}

