"""Stable-Baselines3 SAC with its HerReplayBuffer on ``ghgg/FetchPush-v0``: another library's HER on our scenes.

    pip install torch==2.13.0      # a CPU build of torch first (on our machines that version lies on disk)
    pip install -e '.[sb3]'        # stable-baselines3
    python examples/sb3_her.py --steps 200000 [--eval-every 10000] [--seed 0] [--scene FetchPush]

Prints one JSON line per evaluation: env steps so far, the deterministic test success over --eval-episodes fresh
episodes (``info["is_success"]`` at the last step, as ghgg's test_success) and the training speed in env steps
per second (evaluations left out), for a side-by-side look with ``ghgg train --scene FetchPush --method her``
(whose progress.csv has env_steps and wall_s per iteration).

Hyperparameters: RL Zoo's SAC + HER settings for the Fetch tasks (future strategy with 4 sampled goals, gamma
0.95, tau 0.05, learning rate 1e-3, three hidden layers), with a batch of 256 instead of 2048 to suit a CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import gymnasium as gym
import torch
from stable_baselines3 import SAC, HerReplayBuffer

import ghgg  # noqa: F401  (registers the ghgg/<Scene>-v0 environments)


def evaluate(model: SAC, env: gym.Env, episodes: int, seed: int) -> float:
    """Success at the last step of `episodes` deterministic episodes, seeded seed, seed + 1, ..."""
    successes = 0
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
    return successes / episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="FetchPush", help="a built-in scene (registered as ghgg/<scene>-v0)")
    parser.add_argument("--steps", type=int, default=200_000, help="env steps of training")
    parser.add_argument("--eval-every", type=int, default=10_000, help="env steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)), help="torch CPU threads")
    args = parser.parse_args()

    torch.set_num_threads(args.threads)
    env_id = f"ghgg/{args.scene}-v0"
    env, test_env = gym.make(env_id), gym.make(env_id)
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                buffer_size=1_000_000, batch_size=256, learning_starts=1_000, learning_rate=1e-3, gamma=0.95,
                tau=0.05, policy_kwargs={"net_arch": [256, 256, 256]}, seed=args.seed, device="cpu", verbose=0)
    trained_s, done = 0.0, 0
    while done < args.steps:
        chunk = min(args.eval_every, args.steps - done)
        start = time.perf_counter()
        model.learn(total_timesteps=chunk, reset_num_timesteps=False)
        trained_s += time.perf_counter() - start
        done = model.num_timesteps
        success = evaluate(model, test_env, args.eval_episodes, seed=10_000 + args.seed * args.eval_episodes)
        print(json.dumps({"library": "stable-baselines3 SAC + HerReplayBuffer", "env": env_id, "seed": args.seed,
                          "env_steps": int(done), "test_success": success, "eval_episodes": args.eval_episodes,
                          "train_s": round(trained_s, 1), "env_steps_per_s": round(done / trained_s, 1),
                          "threads": args.threads}), flush=True)
    env.close()
    test_env.close()


if __name__ == "__main__":
    main()
