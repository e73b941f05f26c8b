"""Would a frontier bonus lift LD-HGG's goals? Its matching redone on one checkpoint with a count-based bonus.

LD-HGG's goals on FetchPickObstacle stay at rest against the wall's near side while its pool holds lifted
trajectories (`ghgg diagnose matching`). Exploration methods that need no geometry (MEGA's low-density goals,
OUTPACE's uncertainty term) favour rarely reached points. This probe takes the newest checkpoint of an LD-HGG run
(its pool, learned distance and critic), draws target tasks, and matches them as the run would with a bonus
subtracted from each pool point's cost: β times the distance from the point to its k-th nearest neighbour among the
pool's points (one in 20), which is large where few achieved points lie. It prints, per (k, β), the chosen goals'
heights, their shares more than 2 cm above and below the rest height (below: fallen off the table), and their
median y. Nothing is trained: it asks only what the matching would pick.

    .venv/bin/python experiments/ldhgg_frontier_probe.py runs/learned_distance/FetchPickObstacle-ldhgg-s0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from learned_distance_data import goal_heights, next_matching

from ghgg.analysis.diagnostics import GOAL_RAISED_BY
from ghgg.core.curriculum import Method, trajectory_values


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="an LD-HGG run directory with a checkpoint")
    parser.add_argument("--tasks", type=int, help="target tasks (default: the run's episodes per iteration)")
    args = parser.parse_args()
    matching = next_matching(args.run, args.tasks)
    if matching.config.method is not Method.LDHGG:
        raise SystemExit(f"{args.run}: a {matching.config.method.value} run; the probe reads an LD-HGG run's "
                         "distance")
    trajectories, scene, distance = matching.trajectories, matching.scene, matching.curriculum.metric
    point_distance = distance.distance(trajectories, matching.targets)  # [P, T+1, K]
    values = trajectory_values(trajectories, matching.initial_obs, matching.value_fn)  # [P, T+1]
    value_scale = matching.value_scale(distance)
    start_cost = matching.config.curriculum.start_distance_weight * np.linalg.norm(
        trajectories[:, None, 0] - matching.object_starts[None], axis=-1)  # [P, K]
    points = trajectories.reshape(-1, 3)
    tree = cKDTree(points[::20])
    rest = scene.object_start.center[2]
    at_rest = np.abs(trajectories[..., 2] - rest) <= GOAL_RAISED_BY
    for k in (10, 30):
        neighbour = tree.query(points, k=k + 1)[0][:, -1].reshape(trajectories.shape[:2])  # [P, T+1], m
        for beta in (0.0, 0.5, 1.0, 2.0, 4.0):
            point_cost = point_distance - value_scale * values[:, :, None] - beta * neighbour[:, :, None]
            best_t = point_cost.argmin(axis=1)  # [P, K]
            best = np.take_along_axis(point_cost, best_t[:, None, :], axis=1)[:, 0, :]
            rows, columns = linear_sum_assignment(start_cost + best)
            goals = trajectories[rows, best_t[rows, columns]]
            print(json.dumps({
                "run": str(args.run), "iteration": matching.iteration, "k": k, "beta": beta,
                "bonus_median_at_rest": round(float(np.median(neighbour[at_rest])), 4),
                "bonus_median_raised": round(float(np.median(neighbour[trajectories[..., 2] > rest + GOAL_RAISED_BY])), 4),
                **goal_heights(goals, scene),
                "goals_below_rest": round(float(np.mean(goals[:, 2] < rest - GOAL_RAISED_BY)), 2),
                "goal_y_median": round(float(np.median(goals[:, 1])), 3)}))


if __name__ == "__main__":
    main()
