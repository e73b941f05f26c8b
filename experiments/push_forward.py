"""A candidate recipe on the push-forward task of tests/test_learning.py: a minute's check before a screening run.

    .venv/bin/python experiments/push_forward.py [--case LABEL=KEY=VALUE[,KEY=VALUE ...] ...] [--seeds 0 1 2]
                                                 [--method her] [--iterations 10]
                                                 [--out results/plus/push_forward.jsonl]

HER (or `--method hgg` / `ghgg`) on `ghgg.envs.scenes.PUSH_FORWARD` with the tiny learner of tests/test_learning.py
(10 episodes and 100 updates per iteration, 20 test episodes), each case's overrides on top, every case with every
seed. Prints (and with --out writes) one JSON line per case and seed: its test success per iteration, the mean over
iterations 5-10, and the iteration at which HGG's or G-HGG's curriculum stopped (null: it did not). The task is
small and its seeds far apart (the paper recipe, HER: 0.30, 0.33 and 0.00 with seeds 0-2), so it can warn of a
change that breaks learning, not rank two that do not.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from ghgg.core.agent import AgentConfig
from ghgg.envs.scenes import PUSH_FORWARD
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig, apply_overrides

DEFAULT_CASES = (
    "paper=",
    "mrl_explore=random_action_prob=0.2,action_noise_std=0.1",
    "mrl_explore_action_l2=random_action_prob=0.2,action_noise_std=0.1,agent.action_l2=0.01",
    "td3=agent.twin_critics=true,agent.target_noise=0.2",
)
EARLY = slice(4, 10)
"""Iterations 5-10, as tests/test_learning.py reads them."""


def parse_case(text: str) -> tuple[str, list[str]]:
    """LABEL=KEY=VALUE[,KEY=VALUE ...] (or LABEL= for the paper recipe) -> (label, overrides)."""
    label, _, rest = text.partition("=")
    overrides = [override for override in rest.split(",") if override]
    try:
        if not label or "." in label:
            raise ValueError("no label")
        apply_overrides(TrainConfig(), overrides)  # a bad key or value fails here, before any run
    except ValueError as error:
        raise SystemExit(f"--case {text!r}: expected LABEL=KEY=VALUE[,KEY=VALUE ...], e.g. "
                         f"td3=agent.twin_critics=true ({error})") from None
    return label, overrides


def run_case(overrides: list[str], seed: int, iterations: int, run_dir: Path, method: str = "her") -> list[dict]:
    config = apply_overrides(
        TrainConfig(method=method, iterations=iterations, seed=seed, episodes_per_iteration=10, rollout_batch=10,
                    updates_per_episode=10, warmup_steps=500, eval_episodes=20,
                    agent=AgentConfig(hidden_size=64, batch_size=128)), overrides)
    return TrainingRun.create(config, run_dir, scene=PUSH_FORWARD).run(progress=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", action="append", help=f"LABEL=KEY=VALUE[,...]; default {DEFAULT_CASES}")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--method", choices=("her", "hgg", "ghgg"), default="her")
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--out", help="also write the JSON lines here")
    args = parser.parse_args(argv)
    cases = [parse_case(text) for text in (args.case or DEFAULT_CASES)]
    lines = []
    with tempfile.TemporaryDirectory() as scratch:
        for seed in args.seeds:
            for label, overrides in cases:
                rows = run_case(overrides, seed, args.iterations, Path(scratch) / f"{label}-s{seed}", args.method)
                success = [row["test_success"] for row in rows]
                early = success[EARLY]
                row = {"case": label, "method": args.method, "overrides": overrides, "seed": seed,
                       "test_success": success, "goals_stopped_at": rows[-1]["goals_stopped"] or None,
                       "mean_iterations_5_10": round(float(np.mean(early)), 3) if early else None}
                lines.append(json.dumps(row))
                print(lines[-1], flush=True)
    if args.out:
        Path(args.out).write_text("\n".join(lines) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
