"""Would a frontier bonus lift LD-HGG's goals? Its matching redone on one checkpoint with a count-based bonus.

LD-HGG's goals on FetchPickObstacle stay at rest against the wall's near side while its pool holds lifted
trajectories (`ghgg diagnose matching`). Exploration methods that need no geometry (MEGA's low-density goals,
OUTPACE's uncertainty term) favour rarely reached points. This probe takes the newest checkpoint of an LD-HGG run
(its pool, learned distance and critic), draws target tasks, and matches them as the run would with a bonus
subtracted from each pool point's cost: β times the distance from the point to its k-th nearest neighbour among the
pool's points (one in 20), which is large where few achieved points lie. It prints, per (k, β), the chosen goals'
heights and share raised more than 2 cm, and their median y. Nothing is trained: it asks only what the matching
would pick.

    .venv/bin/python experiments/ldhgg_frontier_probe.py runs/learned_distance/FetchPickObstacle-ldhgg-s0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from ghgg.core import agent
from ghgg.core.curriculum import GoalCurriculum, Method, trajectory_values
from ghgg.runs.checkpoint import read_arrays
from ghgg.runs.loading import load_agent
from ghgg.runs.rundir import newest_checkpoint

RAISED = 0.02  # m above the object's rest height


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="an LD-HGG run directory with a checkpoint")
    parser.add_argument("--tasks", type=int, default=50)
    args = parser.parse_args()
    config, scene, state, iteration = load_agent(args.run)
    if config.method is not Method.LDHGG:
        raise SystemExit(f"{args.run}: a {config.method.value} run; the probe reads an LD-HGG run's distance")
    directory, _ = newest_checkpoint(args.run)
    saved = read_arrays(directory / "curriculum.npz")
    curriculum = GoalCurriculum(scene, Method.LDHGG, config.curriculum, obs_dim=saved["pool.initial_obs"].shape[1],
                                gamma=config.agent.gamma)
    curriculum.load_state_dict(saved)
    trajectories, initial_obs = curriculum.pool.padded(config.curriculum.pool_size)
    rng = np.random.default_rng(0)
    object_starts, targets = scene.sample_object_starts(rng, args.tasks), scene.goal.sample(rng, args.tasks)
    distance = curriculum.metric.distance(trajectories, targets)  # [P, T+1, K]
    values = trajectory_values(trajectories, initial_obs, lambda o, g: np.asarray(agent.value(state, o, g)))
    value_scale = curriculum.estimate_max_dis(np.random.default_rng(0)) * (1 - config.agent.gamma) \
        / config.curriculum.lipschitz
    start_cost = config.curriculum.start_distance_weight * np.linalg.norm(
        trajectories[:, None, 0] - object_starts[None], axis=-1)  # [P, K]
    points = trajectories.reshape(-1, 3)
    tree = cKDTree(points[::20])
    rest = scene.object_start.center[2]
    raised = trajectories[..., 2] > rest + RAISED
    for k in (10, 30):
        neighbour = tree.query(points, k=k + 1)[0][:, -1].reshape(trajectories.shape[:2])  # [P, T+1], m
        for beta in (0.0, 0.5, 1.0, 2.0, 4.0):
            point_cost = distance - value_scale * values[:, :, None] - beta * neighbour[:, :, None]
            best_t = point_cost.argmin(axis=1)  # [P, K]
            best = np.take_along_axis(point_cost, best_t[:, None, :], axis=1)[:, 0, :]
            rows, columns = linear_sum_assignment(start_cost + best)
            goals = trajectories[rows, best_t[rows, columns]]
            print(json.dumps({
                "run": str(args.run), "iteration": iteration, "k": k, "beta": beta,
                "bonus_median_at_rest": round(float(np.median(neighbour[~raised])), 4),
                "bonus_median_raised": round(float(np.median(neighbour[raised])), 4),
                "goal_z_median": round(float(np.median(goals[:, 2])), 3),
                "goal_z_p90": round(float(np.quantile(goals[:, 2], 0.9)), 3),
                "goals_raised": round(float(np.mean(goals[:, 2] > rest + RAISED)), 2),
                "goals_below_rest": round(float(np.mean(goals[:, 2] < rest - RAISED)), 2),
                "goal_y_median": round(float(np.median(goals[:, 1])), 3)}))


if __name__ == "__main__":
    main()
