"""Would a frontier bonus lift LD-HGG's goals? Its matching redone on one checkpoint with a count-based bonus.

LD-HGG's goals on FetchPickObstacle stay at rest against the wall's near side while its pool holds lifted
trajectories (`ghgg diagnose matching`). Exploration methods that need no geometry (MEGA's low-density goals,
OUTPACE's uncertainty term) favour rarely reached points. This probe takes the newest checkpoint of an LD-HGG run
(its pool, learned distance and critic), draws target tasks, and matches them as the run would with a bonus
subtracted from each pool point's cost: β times the distance from the point to its k-th nearest neighbour among the
pool's points (one in 20), which is large where few achieved points lie (`ghgg.core.curriculum.frontier`), once
for every point and once only for points inside the scene's field (`curriculum.frontier_bonus`, which keeps falls
off the table out). It prints, per (bonus, k, β), the chosen goals' heights, their shares more than 2 cm above and
below the rest height (below: fallen off the table), and their median y. Nothing is trained: it asks only what the
matching would pick.

    .venv/bin/python experiments/ldhgg_frontier_probe.py runs/learned_distance/FetchPickObstacle-ldhgg-s0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from learned_distance_data import goal_heights, matched_goals, next_matching

from ghgg.analysis.diagnostics import GOAL_RAISED_BY
from ghgg.core.curriculum import Method, frontier

BETAS = (0.0, 1.0, 2.0, 4.0, 8.0)  # the bonus's weights tried (1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="an LD-HGG run directory with a checkpoint")
    parser.add_argument("--tasks", type=int, help="target tasks (default: the run's episodes per iteration)")
    args = parser.parse_args()
    matching = next_matching(args.run, args.tasks)
    if matching.config.method is not Method.LDHGG:
        raise SystemExit(f"{args.run}: a {matching.config.method.value} run; the probe reads an LD-HGG run's "
                         "distance")
    trajectories, scene = matching.trajectories, matching.scene
    rest = scene.object_start.center[2]
    at_rest = np.abs(trajectories[..., 2] - rest) <= GOAL_RAISED_BY
    raised = trajectories[..., 2] > rest + GOAL_RAISED_BY
    achieved = matching.curriculum.pool.trajectories[:len(matching.curriculum.pool)]
    for where, field in (("anywhere", None), ("in the field", scene.field)):
        for k in (10, 30):
            neighbour = frontier(trajectories, achieved, field, k)  # [P, T+1], m
            for beta in BETAS:
                goals = matched_goals(matching, matching.curriculum.metric, point_bonus=beta * neighbour)
                print(json.dumps({
                    "run": str(args.run), "iteration": matching.iteration, "bonus": where, "k": k, "beta": beta,
                    "bonus_median_at_rest": round(float(np.median(neighbour[at_rest])), 4),
                    "bonus_median_raised": round(float(np.median(neighbour[raised])), 4),
                    **goal_heights(goals, scene),
                    "goal_z_p90": round(float(np.quantile(goals[:, 2], 0.9)), 3),
                    "goals_below_rest": round(float(np.mean(goals[:, 2] < rest - GOAL_RAISED_BY)), 2),
                    "goal_y_median": round(float(np.median(goals[:, 1])), 3)}), flush=True)

if __name__ == "__main__":
    main()
