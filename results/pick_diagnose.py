"""Per iteration of a pick run, what its stored exploration episodes did with the block: for a scene that lags.

    python results/pick_diagnose.py runs/pick_noobstacle/FetchPickNoObstacle-ghgg-s0 [--every 10]

Prints one JSON object per stored iteration (from the run's replay chunks, so only its last 200 iterations):
test_success (progress.csv); over that iteration's exploration episodes the fractions in which the block was
touched (moved more than 1 cm), lifted (its centre more than 2.5 cm above its resting height at some step),
held (lifted with the grip site within 3 cm of it), still held at the last step, and succeeded; the median
distance from the block to the exploration goal at the last step; and where the failed episodes left the block:
untouched, pushed along the table, in the air, or off the table (fractions of the failed episodes).
`hold_table.py` turns these files into a README's table.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from collect import RAISED_BY  # a block centre this far above its resting height counts as lifted

from ghgg.core.curriculum import CurriculumConfig
from ghgg.runs.rundir import load_run_config, read_progress
from ghgg.envs.scenes import TABLE_TOP_Z

MOVED = CurriculumConfig().min_object_motion
HELD_WITHIN = 0.03  # grip site this close to the block's centre while it is lifted: held, not thrown


def held_steps(block: np.ndarray, grip: np.ndarray, rest_z: float) -> np.ndarray:
    """[episodes, T+1] whether the block is held at each step: lifted, with the grip site within HELD_WITHIN."""
    return (block[..., 2] > rest_z + RAISED_BY) & (np.linalg.norm(grip - block, axis=-1) < HELD_WITHIN)


def iteration_row(chunk: dict[str, np.ndarray], rest_z: float) -> dict[str, float]:
    block, grip = chunk["achieved_goal"], chunk["obs"][..., 0:3]  # [episodes, T+1, 3]
    goal = chunk["desired_goal"][:, -1]
    success = chunk["success"].astype(bool)
    lifted_steps = block[..., 2] > rest_z + RAISED_BY
    held = held_steps(block, grip, rest_z)
    touched = np.linalg.norm(block - block[:, :1], axis=-1).max(axis=1) > MOVED
    off_table = block[:, -1, 2] < TABLE_TOP_Z
    in_air = lifted_steps[:, -1] & ~off_table
    failed = ~success
    ends = {"untouched": ~touched, "pushed": touched & ~in_air & ~off_table, "in_air": in_air,
            "off_table": off_table}
    return {
        "touched": float(touched.mean()),
        "lifted": float(lifted_steps.any(axis=1).mean()),
        "held": float(held.any(axis=1).mean()),
        "held_at_end": float(held[:, -1].mean()),
        "success": float(success.mean()),
        "final_distance_median": round(float(np.median(np.linalg.norm(block[:, -1] - goal, axis=-1))), 3),
        "failed_ends": {name: round(float(np.mean(where[failed])), 2) if failed.any() else None
                        for name, where in ends.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--every", type=int, default=1, help="print every N-th stored iteration")
    args = parser.parse_args()
    _, scene = load_run_config(args.run_dir)
    rest_z = TABLE_TOP_Z + scene.object_half_size
    progress = read_progress(args.run_dir)
    test_success = dict(zip(progress["iteration"].astype(int), progress["test_success"]))
    for path in sorted((args.run_dir / "replay").glob("*.npz"))[::args.every]:
        with np.load(path) as data:
            chunk = {key: data[key] for key in ("achieved_goal", "obs", "desired_goal", "success")}
        iteration = int(path.stem)
        row = {"iteration": iteration, "test_success": float(test_success.get(iteration, np.nan))}
        row.update(iteration_row(chunk, rest_z))
        print(json.dumps(row))


if __name__ == "__main__":
    main()
