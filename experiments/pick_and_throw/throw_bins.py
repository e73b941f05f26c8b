"""Per bin of FetchPickAndThrow, how a run's deterministic policy does: which bins it fills, and how far it
carries the block before letting it go.

    python experiments/pick_and_throw/throw_bins.py runs/pick_and_throw/FetchPickAndThrow-ghgg-s0 \
        [--episodes-per-bin 20]

Prints one JSON object: the checkpoint's iteration and, for each of the 8 goal points, the test success over
that many episodes (object starts drawn as in training), the median final block position, the median of the
grip site's largest x in an episode, and the median x of the block where it was last held (grip site within
3 cm of it while lifted). The far bins' centres lie beyond the arm's reach (about 1.07 m from the shoulder in
x-y, `ghgg.envs.scenes`), so a block can get there only by being let go early: thrown or dropped over the wall.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ghgg.analysis.diagnostics import held_steps
from ghgg.envs.scenes import TABLE_TOP_Z
from ghgg.envs.sim.batch import FetchBatch
from ghgg.runs.loading import load_agent
from ghgg.training.rollout import RolloutMode, rollout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--episodes-per-bin", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    config, scene, state, iteration = load_agent(args.run_dir)
    if not scene.goal.points:
        parser.error(f"{args.run_dir} is a {scene.name} run, whose goals are a box, not bins: expected a "
                     "FetchPickAndThrow run (or another scene whose goals are points)")
    points = np.asarray(scene.goal.points, float)
    per = args.episodes_per_bin
    goals = np.repeat(points, per, axis=0)
    rng = np.random.default_rng(args.seed)
    with FetchBatch(scene, len(goals), nthread=1) as env:
        episodes = rollout(env, state, scene.sample_object_starts(rng, len(goals)), goals, rng,
                           mode=RolloutMode.DETERMINISTIC)
    grip, block = episodes.obs[:, :, 0:3], episodes.achieved_goal
    held = held_steps(block, grip, TABLE_TOP_Z + scene.object_half_size)
    last_held = np.array([block[e, np.flatnonzero(h)[-1], 0] if h.any() else np.nan for e, h in enumerate(held)])
    bins = []
    for k, point in enumerate(points):
        s = slice(k * per, (k + 1) * per)
        bins.append({
            "goal": np.round(point, 4).tolist(),
            "success": float(episodes.success[s].mean()),
            "final_block_median": np.round(np.median(block[s, -1], axis=0), 3).tolist(),
            "grip_x_max_median": round(float(np.median(grip[s, :, 0].max(axis=1))), 3),
            "last_held_block_x_median": (round(float(np.nanmedian(last_held[s])), 3)
                                         if np.isfinite(last_held[s]).any() else None),
        })
    print(json.dumps({"run": args.run_dir.name, "iteration": iteration, "episodes_per_bin": per,
                      "success": float(episodes.success.mean()), "bins": bins}, indent=1))


if __name__ == "__main__":
    main()
