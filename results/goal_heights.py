"""Heights of a run's exploration goals, pooled over blocks of iterations: for a pick scene whose goals stay low.

    python results/goal_heights.py runs/pick_noobstacle_fine_neighbourhood3/FetchPickNoObstacle-ghgg-s0 [--every 25]

Reads the run's goals/ files (one per iteration) and progress.csv. Prints one JSON object per block of `--every`
iterations: the median and 90th percentile of the exploration goals' heights, the share of them more than 2 cm
above the block's resting height, and the mean test and exploration success (collect.py's goal_heights.csv has the
same per iteration).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from collect import GOAL_RAISED_BY

from ghgg.runs.rundir import load_run_config, read_progress


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--every", type=int, default=25)
    args = parser.parse_args()
    rest_height = load_run_config(args.run_dir)[1].object_start.center[2]
    progress = read_progress(args.run_dir)  # columns
    row_of = {int(i): n for n, i in enumerate(progress["iteration"])}
    files = sorted((args.run_dir / "goals").glob("*.npz"))
    for start in range(0, len(files), args.every):
        block = files[start:start + args.every]
        iterations = [int(path.stem) for path in block]
        heights = np.concatenate([np.load(path)["exploration_goals"][:, 2] for path in block])
        rows = [row_of[i] for i in iterations if i in row_of]
        print(json.dumps({
            "iterations": [iterations[0], iterations[-1]],
            "goal_height_median": round(float(np.median(heights)), 4),
            "goal_height_p90": round(float(np.quantile(heights, 0.9)), 4),
            "goals_raised_share": round(float(np.mean(heights > rest_height + GOAL_RAISED_BY)), 3),
            "test_success": round(float(np.mean(progress["test_success"][rows])), 3),
            "explore_success": round(float(np.mean(progress["explore_success"][rows])), 3)}))


if __name__ == "__main__":
    main()
