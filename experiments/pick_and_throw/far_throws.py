"""How a FetchPickAndThrow agent's blocks get into the far row of bins: over the middle wall in free flight, or by
a skip off a wall top (results/pick_physics/throw_reach.md found no scripted free-flight throw that gets there).

    python experiments/pick_and_throw/far_throws.py runs/pick_and_throw/FetchPickAndThrow-ghgg-s0 \
        [--episodes-per-bin 20]

Runs the run's deterministic policy on 20 episodes per far bin (object starts drawn as in throw_bins.py,
seed 0) and prints one JSON object: per episode the goal, success, final block position, the block's highest point,
its height where it crosses the middle wall's near face (x = 1.715; clearing the wall needs a centre above 0.525),
and whether it rested on a wall top at some step (centre within 6 mm of 0.525 over the first or middle wall); and
the counts over all episodes.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ghgg.training.rollout import RolloutMode, rollout
from ghgg.runs.loading import load_agent
from ghgg.envs.sim.batch import FetchBatch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--episodes-per-bin", type=int, default=20)
    args = parser.parse_args()
    _, scene, state, iteration = load_agent(args.run_dir)
    if scene.name != "FetchPickAndThrow":
        parser.error(f"{args.run_dir} is a {scene.name} run: expected FetchPickAndThrow")
    first_wall, middle_wall = scene.obstacles[:2]  # the walls across the bins before the near and the far row
    on_wall_top_z = middle_wall.high[2] + scene.object_half_size  # the block's centre resting on a wall's top
    points = np.asarray(scene.goal.points, float)
    goals = np.repeat(points[points[:, 0] > middle_wall.center[0]], args.episodes_per_bin, axis=0)
    rng = np.random.default_rng(0)
    with FetchBatch(scene, len(goals), nthread=1) as env:
        episodes = rollout(env, state, scene.sample_object_starts(rng, len(goals)), goals, rng,
                           mode=RolloutMode.DETERMINISTIC)
    face = middle_wall.low[0]
    records = []
    for path, goal, success in zip(episodes.achieved_goal, goals, episodes.success):
        crossing = np.flatnonzero((path[:-1, 0] < face) & (path[1:, 0] >= face))
        on_top = [bool(np.any((np.abs(path[:, 0] - wall.center[0]) < 2 * wall.half_size[0])
                              & (np.abs(path[:, 2] - on_wall_top_z) < 0.006))) for wall in (first_wall, middle_wall)]
        records.append({"goal": goal.round(4).tolist(), "success": bool(success),
                        "final_block": path[-1].round(3).tolist(), "z_max": round(float(path[:, 2].max()), 3),
                        "z_at_middle_wall": round(float(path[crossing[0], 2]), 3) if len(crossing) else None,
                        "rested_on_first_wall_top": on_top[0], "rested_on_middle_wall_top": on_top[1]})
    beyond = [r for r in records if r["final_block"][0] > middle_wall.high[0]]
    free = [r for r in beyond if not (r["rested_on_first_wall_top"] or r["rested_on_middle_wall_top"])]
    print(json.dumps({
        "run": args.run_dir.name, "iteration": iteration, "episodes": len(records),
        "successes": sum(r["success"] for r in records),
        "ended_beyond_the_middle_wall": len(beyond), "of_those_never_on_a_wall_top": len(free),
        "successes_never_on_a_wall_top": sum(r["success"] for r in free), "episodes_detail": records}, indent=1))


if __name__ == "__main__":
    main()
