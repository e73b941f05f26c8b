"""Per iteration of a FetchPushLabyrinth run, what its stored exploration episodes did: for looking into a dip.

    python results/diagnose.py runs/labyrinth/FetchPushLabyrinth-ghgg-s1 --iterations 130 160

Prints one JSON object per iteration (from the run's replay chunks, so only its last 200 iterations):
test_success (progress.csv), block_moved (fraction of episodes whose block moved more than 1 cm, the pool's
rule), gripper_z (mean gripper height over all steps, m; the walls' top is at 0.60) and, over all stored
episodes, how much of the EBP energy the episodes with a raised block hold against their share of episodes
(equal shares: the hops do not take over the prioritised sampling), and where the failed episodes of the chosen
iterations left the block: off the table, in the start pocket, the corridor, the goal pocket (but more than the
threshold from the goal) or elsewhere (fractions of the failed episodes).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from collect import RAISED_Z, REGIONS, TABLE_TOP

from ghgg.core.curriculum import CurriculumConfig
from ghgg.core.replay import energy
from ghgg.runs.rundir import read_progress

MOVED = CurriculumConfig().min_object_motion


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--iterations", type=int, nargs=2, metavar=("FIRST", "LAST"))
    args = parser.parse_args()
    progress = read_progress(args.run_dir)
    test_success = dict(zip(progress["iteration"].astype(int), progress["test_success"]))
    energies, raised, failed_ends = [], [], []
    for path in sorted((args.run_dir / "replay").glob("*.npz")):
        with np.load(path) as chunk:
            block, gripper = chunk["achieved_goal"], chunk["obs"][..., 0:3]
            chunk_success = chunk["success"]
        energies.append(energy(block))
        raised.append(block[..., 2].max(axis=1) > RAISED_Z)
        iteration = int(path.stem)
        if args.iterations and not args.iterations[0] <= iteration <= args.iterations[1]:
            continue
        failed_ends.append(block[chunk_success == 0, -1])
        moved = np.linalg.norm(block[:, -1] - block[:, 0], axis=-1) > MOVED
        print(json.dumps({"iteration": iteration, "test_success": float(test_success.get(iteration, np.nan)),
                          "block_moved": round(float(moved.mean()), 3),
                          "gripper_z": round(float(gripper[..., 2].mean()), 3)}))
    energies, raised = np.concatenate(energies), np.concatenate(raised)
    print(json.dumps({"episodes": len(energies), "raised_share_of_episodes": round(float(raised.mean()), 3),
                      "raised_share_of_energy": round(float(energies[raised].sum() / energies.sum()), 3)}))
    if not failed_ends:
        raise SystemExit(f"{args.run_dir}: no replay chunk in iterations {args.iterations}")
    ends = np.concatenate(failed_ends)
    x, y, on_table = ends[:, 0], ends[:, 1], ends[:, 2] >= TABLE_TOP
    where = {"off_table": ~on_table, **{name: on_table & REGIONS[name](x, y)
                                        for name in ("start_pocket", "corridor", "goal_pocket")}}
    where["elsewhere"] = ~np.any(list(where.values()), axis=0)
    print(json.dumps({"failed_episodes": len(ends),
                      "failed_block_ends": {name: round(float(inside.mean()), 3) for name, inside in where.items()}}))


if __name__ == "__main__":
    main()
