"""Two training runs one after the other (each with all cores) against side by side (each pinned to its share
of the cores, XLA and MuJoCo thread counts set to match), both through `ghgg sweep`. Prints one JSON object.

The pair is two FetchPushLabyrinth G-HGG seeds at the paper's settings, shortened to `--iterations`, with the
warm-up cut to one iteration's 5,000 steps so that every iteration runs its 1,000 updates.
`pair_speedup` = sequential_s / side_by_side_s: above 1, a queue of runs finishes sooner with `--jobs 2`.
`same_results`: every row of both runs' progress.csv (timings left out) and their final agents are equal, bit for
bit, between the two ways.

    python benchmarks/parallel_runs.py [--iterations 6]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ghgg.runs.checkpoint import read_arrays
from ghgg.runs.rundir import PROGRESS_COLUMNS, TIMING_COLUMNS, read_progress


def sweep_seconds(root: Path, jobs: int, iterations: int) -> float:
    command = [sys.executable, "-m", "ghgg.cli", "sweep", "--scenes", "FetchPushLabyrinth", "--methods", "ghgg",
               "--seeds", "0", "1", "--iterations", str(iterations), "--root", str(root), "--jobs", str(jobs),
               "warmup_steps=5000"]
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def same_results(run: Path, other: Path) -> bool:
    rows, other_rows = read_progress(run), read_progress(other)
    agent, other_agent = read_arrays(run / "checkpoint" / "agent.npz"), read_arrays(other / "checkpoint" / "agent.npz")
    return (all(np.array_equal(rows[c], other_rows[c], equal_nan=True)  # close_fraction is nan before matching
                for c in PROGRESS_COLUMNS if c not in TIMING_COLUMNS)
            and agent.keys() == other_agent.keys()
            and all(np.array_equal(agent[k], other_agent[k]) for k in agent))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=6)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sequential = sweep_seconds(Path(tmp) / "sequential", 1, args.iterations)
        side_by_side = sweep_seconds(Path(tmp) / "side_by_side", 2, args.iterations)
        same = all(same_results(Path(tmp) / "sequential" / run, Path(tmp) / "side_by_side" / run)
                   for run in ("FetchPushLabyrinth-ghgg-s0", "FetchPushLabyrinth-ghgg-s1"))
    print(json.dumps({"benchmark": "parallel_runs", "cores": len(os.sched_getaffinity(0)), "runs": 2,
                      "iterations_per_run": args.iterations, "sequential_s": round(sequential, 1),
                      "side_by_side_s": round(side_by_side, 1), "pair_speedup": round(sequential / side_by_side, 3),
                      "same_results": same}))


if __name__ == "__main__":
    main()
