"""Seconds per iteration of recipes and methods, measured in one run: each case's ratio to the first.

Each case is one FetchPushLabyrinth run in the paper's protocol (50 episodes × 100 steps, the recipe's updates,
100 test episodes) with `warmup_steps=0`, so that every iteration updates; one warm-up iteration (compilation)
is left out and the next `--iterations` are timed. The cases run one after the other, in the order given, each
`--repeats` times interleaved (A B A B ...), and the fastest mean of each case is kept: the machine's speed drifts,
so compare only the ratios within one run.

    python benchmarks/recipes.py                                   # paper G-HGG, plus G-HGG, HGG, LD-HGG, HER
    python benchmarks/recipes.py --case paper=ghgg --case u40=ghgg:updates_per_episode=40

Prints one JSON object: per case the mean seconds per iteration and per phase, and `ratio` to the first case.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig, apply_overrides

# HER's iteration is also the paper recipe's G-HGG iteration once its curriculum has stopped, which plus's never does
DEFAULT_CASES = ("paper=ghgg", "plus=ghgg:preset=plus", "hgg=hgg", "ldhgg=ldhgg", "her=her")
PHASES = ("wall_s", "sim_s", "update_s", "eval_s", "curriculum_s")


def parse_case(text: str) -> tuple[str, str, list[str]]:
    """LABEL=METHOD[:KEY=VALUE[:KEY=VALUE ...]] -> (label, method, overrides)."""
    label, _, rest = text.partition("=")
    method, *overrides = rest.split(":")
    if not label or not method:
        raise SystemExit(f"--case {text!r}: expected LABEL=METHOD[:KEY=VALUE...], e.g. plus=ghgg:preset=plus")
    return label, method, overrides


def time_case(method: str, overrides: list[str], iterations: int, scene: str) -> dict[str, float]:
    config = apply_overrides(TrainConfig(), [f"scene={scene}", f"method={method}", f"iterations={iterations + 1}",
                                             "warmup_steps=0", *overrides])
    with tempfile.TemporaryDirectory() as tmp:
        run = TrainingRun.create(config, Path(tmp) / "run")
        try:
            run.run_iteration()  # compiles act / update / value
            rows = [run.run_iteration() for _ in range(iterations)]
        finally:
            run.close()
    return {phase: float(np.mean([row[phase] for row in rows])) for phase in PHASES}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", action="append", help=f"LABEL=METHOD[:KEY=VALUE...]; default {DEFAULT_CASES}")
    parser.add_argument("--iterations", type=int, default=2, help="timed iterations per case and repeat")
    parser.add_argument("--repeats", type=int, default=2, help="interleaved repeats of every case")
    parser.add_argument("--scene", default="FetchPushLabyrinth")
    args = parser.parse_args()
    cases = [parse_case(text) for text in (args.case or DEFAULT_CASES)]
    best: dict[str, dict[str, float]] = {}
    for _ in range(args.repeats):
        for label, method, overrides in cases:
            measured = time_case(method, overrides, args.iterations, args.scene)
            if label not in best or measured["wall_s"] < best[label]["wall_s"]:
                best[label] = measured
    first = best[cases[0][0]]["wall_s"]
    print(json.dumps({
        "scene": args.scene, "timed_iterations": args.iterations, "repeats": args.repeats,
        "cases": {label: {"method": method, "overrides": overrides,
                          **{phase: round(best[label][phase], 3) for phase in PHASES},
                          "ratio": round(best[label]["wall_s"] / first, 3)} for label, method, overrides in cases},
        "cpu_count": os.cpu_count(), "load_avg": [round(v, 2) for v in os.getloadavg()],
    }))


if __name__ == "__main__":
    main()
