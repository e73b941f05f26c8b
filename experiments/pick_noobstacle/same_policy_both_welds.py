"""One agent, the same tasks and the same exploration noise, under both gripper welds: how often is the block
raised, held, held at the end, and the goal reached? One JSON line per run, goal kind and mode.

    .venv/bin/python experiments/pick_noobstacle/same_policy_both_welds.py RUN_DIR... [--episodes 200] \
        > results/pick_noobstacle/mujoco2_weld/same_policy_both_welds.jsonl

Goals: the scene's targets (in the air), or the same points lowered to the block's resting height (the table
goals G-HGG explores with before its goals climb). 200 episodes each, from the run's newest checkpoint.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from ghgg.analysis.diagnostics import RAISED_BY, held_steps
from ghgg.envs.scenes import GripperWeld
from ghgg.envs.sim import FetchBatch
from ghgg.runs.loading import load_agent
from ghgg.training.rollout import RolloutMode, rollout

EPISODES = 200
SEED = 7


def outcomes(run_dir: Path, loaded: tuple, goal_kind: str, mode: RolloutMode, episodes: int = EPISODES
             ) -> dict[str, dict[str, float]]:
    """`loaded`: the run's `load_agent(run_dir, "latest")`."""
    config, scene, state, iteration = loaded
    row = {}
    for weld in GripperWeld:
        weld_scene = scene.replace(gripper_weld=weld)
        rng = np.random.default_rng(SEED)  # the same tasks and noise under both welds
        starts, goals = weld_scene.sample_object_starts(rng, episodes), weld_scene.goal.sample(rng, episodes)
        if goal_kind == "under_targets":
            goals[:, 2] = starts[0, 2]
        episodes_ = rollout(FetchBatch(weld_scene, episodes, nthread=1), state, starts, goals, rng, mode=mode,
                           random_action_prob=config.random_action_prob, action_noise_std=config.action_noise_std)
        block, grip = episodes_.achieved_goal, episodes_.obs[..., 0:3]
        rest = starts[:, 2:3]
        held = held_steps(block, grip, rest)
        row[weld.value] = {"raised": float((block[..., 2] > rest + RAISED_BY).any(1).mean()),
                           "held": float(held.any(1).mean()), "held_end": float(held[:, -1].mean()),
                           "success": float(episodes_.success.mean())}
    return {"run": str(run_dir), "iteration": iteration, "goals": goal_kind, "mode": mode.value, **row}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR")
    parser.add_argument("--episodes", type=int, default=EPISODES, help=f"per goal kind and mode (default {EPISODES})")
    args = parser.parse_args()
    for run in args.runs:
        loaded = load_agent(run, "latest")
        for goal_kind in ("targets", "under_targets"):
            for mode in (RolloutMode.EXPLORE, RolloutMode.DETERMINISTIC):
                print(json.dumps(outcomes(run, loaded, goal_kind, mode, args.episodes)), flush=True)


if __name__ == "__main__":
    main()
