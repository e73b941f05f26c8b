"""One paper-setting iteration on FetchPushLabyrinth: 50 episodes × 100 steps, 1,000 updates of 256, 100 test
episodes, with G-HGG's matching on the obstacle graph. Prints one JSON object.

`update_overhead` compares the loop's time per update (sampling, relabelling, transfer, fused scan) with a bare
jitted `agent.update_step` on a fixed batch, measured in the same run.

What the iteration cannot go below on this machine, measured in the same run: ``physics_s``, the time spent
inside MuJoCo during the iteration's rollouts and test episodes (`FetchBatch.engine_seconds`), and
``fused_update_ms``, one update of the fused scan on batches already on the device (no sampling, no transfer).
``floor_s`` = physics_s + updates × fused_update_ms; ``iteration_over_floor`` = iteration_s / floor_s.

    python benchmarks/iteration.py [--iterations 3] [--method ghgg]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

from ghgg.core import agent
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig
from ghgg.training.loop import Trainer


def bare_update_ms(trainer: Trainer, repeats: int = 200) -> float:
    batch = {k: v[0] for k, v in trainer.replay.sample(np.random.default_rng(0), 1, 256).items()}
    state, metrics = agent.update_step(trainer.state, batch)
    jax.block_until_ready(metrics)
    start = time.perf_counter()
    for _ in range(repeats):
        state, metrics = agent.update_step(state, batch)
    jax.block_until_ready(metrics)
    return (time.perf_counter() - start) / repeats * 1e3


def fused_update_ms(trainer: Trainer, updates: int, target_update_every: int, repeats: int = 3) -> float:
    """Fastest of `repeats` calls of the fused scan on one fixed set of batches already on the device."""
    batches = jax.device_put(trainer.replay.sample(np.random.default_rng(0), updates, 256))
    state, metrics = agent.update_many(trainer.state, batches, target_update_every=target_update_every)
    jax.block_until_ready(metrics)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        state, metrics = agent.update_many(state, batches, target_update_every=target_update_every)
        jax.block_until_ready(metrics)
        best = min(best, time.perf_counter() - start)
    return best / updates * 1e3


def engine_seconds(trainer: Trainer) -> float:
    return trainer.env.engine_seconds + trainer.eval_env.engine_seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3, help="timed iterations after one warm-up iteration")
    parser.add_argument("--method", default="ghgg", choices=["her", "hgg", "ghgg", "ldhgg"])
    args = parser.parse_args()
    # warmup_steps=0: every iteration, the first included, does its 1,000 updates (the first one compiles).
    config = TrainConfig(scene="FetchPushLabyrinth", method=args.method, iterations=args.iterations + 1,
                         warmup_steps=0)
    with tempfile.TemporaryDirectory() as tmp:
        run = TrainingRun.create(config, Path(tmp) / "run")
        trainer = run.trainer
        run.run_iteration()  # compiles act / update / value
        engine_start = engine_seconds(trainer)
        rows = [run.run_iteration() for _ in range(args.iterations)]
        physics_s = (engine_seconds(trainer) - engine_start) / args.iterations
        updates = config.episodes_per_iteration * config.updates_per_episode
        bare = bare_update_ms(trainer)
        fused = fused_update_ms(trainer, updates, config.target_update_every)
    floor_s = physics_s + updates * fused / 1e3
    mean = {k: float(np.mean([r[k] for r in rows])) for k in ("wall_s", "sim_s", "update_s", "eval_s", "curriculum_s")}
    loop_update_ms = mean["update_s"] / updates * 1e3
    print(json.dumps({
        "scene": config.scene, "method": config.method.value, "timed_iterations": args.iterations,
        "episodes": config.episodes_per_iteration, "steps_per_episode": 100, "updates": updates,
        "eval_episodes": config.eval_episodes,
        "iteration_s": round(mean["wall_s"], 3), "sim_s": round(mean["sim_s"], 3),
        "update_s": round(mean["update_s"], 3), "eval_s": round(mean["eval_s"], 3),
        "curriculum_s": round(mean["curriculum_s"], 3),
        "loop_update_ms": round(loop_update_ms, 3), "bare_update_ms": round(bare, 3),
        "update_overhead": round(loop_update_ms / bare, 3),
        "physics_s": round(physics_s, 3), "fused_update_ms": round(fused, 3), "floor_s": round(floor_s, 3),
        "iteration_over_floor": round(mean["wall_s"] / floor_s, 3),
        "cpu_count": os.cpu_count(), "load_avg": list(os.getloadavg()),
    }))


if __name__ == "__main__":
    main()
