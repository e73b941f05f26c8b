"""What happens to the cube in the first steps of the paper scenes' starts, where it often overlaps the fingers.

For each paper scene: 400 seeded resets (seed 1), the overlap of the cube with the fingers or palm at reset
(`FetchBatch.object_robot_penetration`), then 10 steps of zero actions: how far the cube moves, how fast, how
high, and whether it leaves the table; for the pick scenes also 10 steps that only open the fingers. Writes
results/start_states/start_states.json (or the file --out names).

    .venv/bin/python experiments/start_states/measure.py [--resets 400] [--out results/start_states/start_states.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ghgg.envs.scenes import PAPER_SCENES, SCENES
from ghgg.envs.sim import FetchBatch

RESETS, STEPS = 400, 10
RESULTS = Path(__file__).resolve().parents[2] / "results" / "start_states"


def measure(name: str, action: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0), resets: int = RESETS
            ) -> dict:
    scene = SCENES[name]
    batch = FetchBatch(scene, resets)
    obs = batch.reset(seed=1)
    grip, start = obs["observation"][:, 0:3], obs["achieved_goal"]
    depth = batch.object_robot_penetration()
    path, speed = [], []
    for _ in range(STEPS):
        o = batch.step(np.tile(action, (resets, 1))).observation["observation"]
        path.append(o[:, 3:6])
        speed.append(np.linalg.norm(o[:, 14:17] + o[:, 20:23], axis=1) / scene.step_time)  # m/s, world frame
    path, speed = np.array(path), np.array(speed)
    moved = np.linalg.norm(path - start, axis=-1).max(axis=0)
    overlapping = depth > 0.002
    table = scene.tables[0]
    off_table = ~np.all((path[-1, :, :2] > table.low[:2]) & (path[-1, :, :2] < table.high[:2]), axis=-1)
    return {
        "grip_site_at_reset": grip.mean(axis=0).round(4).tolist(),
        "overlap_over_2mm_fraction": round(float(overlapping.mean()), 3),
        "overlap_depth_max_m": round(float(depth.max()), 4),
        "moved_over_1cm_fraction": round(float((moved > 0.01).mean()), 3),
        "moved_m_overlapping": {"median": round(float(np.median(moved[overlapping])), 4),
                                "p95": round(float(np.percentile(moved[overlapping], 95)), 4),
                                "max": round(float(moved.max()), 4)},
        "moved_m_not_overlapping_max": round(float(moved[~overlapping].max()), 4),
        "speed_max_m_per_s": round(float(speed.max()), 3),
        "rose_over_1cm": int((path[..., 2].max(axis=0) > start[:, 2] + 0.01).sum()),
        "left_the_table": int(off_table.sum()),
        "at_rest_after_10_steps": bool(np.all(np.linalg.norm(path[-1] - path[-2], axis=-1) < 1e-3)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resets", type=int, default=RESETS, help=f"seeded resets per scene (default {RESETS})")
    parser.add_argument("--out", type=Path, default=RESULTS / "start_states.json")
    args = parser.parse_args()
    n = args.resets
    results = {"resets": n, "zero_action_steps": STEPS, "seed": 1,
               "scenes": {name: measure(name, resets=n) for name in PAPER_SCENES},
               # Not the start's handling but the Fetch fingers: opening them against the cube flicks it away.
               "fingers_opened_at_start": {name: measure(name, (0.0, 0.0, 0.0, 1.0), resets=n)
                                           for name in PAPER_SCENES if SCENES[name].gripper.value == "free"}}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1) + "\n")
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
