"""Wall-clock to a test success, per recipe: each run's iterations priced at one benchmark run's seconds.

    .venv/bin/python experiments/wall_clock.py --group paper RUN_DIR ... --group plus RUN_DIR ...
        [--benchmark results/benchmarks/recipes_plus.json] [--threshold 0.9] [--out FILE]

Each run's first iteration at which its smoothed test success (as `ghgg summary`) reaches THRESHOLD, and what its
iterations up to there cost at the seconds per iteration of one `benchmarks/recipes.py` run: an iteration with the
curriculum going costs the benchmark's case for the run's recipe and method (G-HGG: `paper` or `plus`; `hgg`,
`ldhgg`), one after the curriculum stopped costs `her`'s (no matching), which is where a later stop costs time.
Iteration counts of several machines compare; their seconds do not (machines of this kind differ 1.7x), so all
seconds here are the one benchmark run's. Per group: the median over its runs (None if half of them or more never
reach the threshold) and its ratio to the first group. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from ghgg.analysis.summary import RunCurve, first_reaching, load_run, moving_average
from ghgg.runs.rundir import RunDirectoryError


def active_case(method: str, preset: str) -> str:
    """The benchmark case whose seconds an iteration of this run costs while its curriculum goes on."""
    if method == "ghgg":
        return preset
    return method  # hgg, ldhgg (the same work under either recipe) and her


def run_seconds(run: RunCurve, seconds: dict[str, float], threshold: float) -> dict:
    first = first_reaching(run.iterations, moving_average(run.test_success), threshold)
    active = seconds[active_case(run.method, run.preset)]
    stopped = run.stop_iteration or None  # the last iteration the curriculum ran (0: it never stopped)
    cost = None
    if first is not None:
        with_curriculum = first if stopped is None else min(first, stopped)
        cost = with_curriculum * active + (first - with_curriculum) * seconds["her"]
    return {"run": str(run.run_dir), "scene": run.scene, "first_iteration": first, "stopped_at": stopped,
            "seconds": None if cost is None else round(cost, 1)}


def median_or_none(values: list[float | None]) -> float | None:
    """The median with a missing value counted as infinitely late."""
    middle = float(np.median([math.inf if value is None else value for value in values]))
    return None if math.isinf(middle) else round(middle, 1)


def missing_cases(groups: dict[str, list[RunCurve]], benchmark: dict) -> list[str]:
    """The benchmark cases the runs' iterations need and `benchmark` lacks (HER's prices every stopped iteration)."""
    needed = {"her"} | {active_case(run.method, run.preset) for group in groups.values() for run in group}
    return sorted(needed - set(benchmark["cases"]))


def wall_clock(groups: dict[str, list[RunCurve]], benchmark: dict, threshold: float) -> dict:
    seconds = {label: case["wall_s"] for label, case in benchmark["cases"].items()}
    result = {}
    for index, (label, group) in enumerate(groups.items()):
        runs = [run_seconds(run, seconds, threshold) for run in group]
        median = median_or_none([run["seconds"] for run in runs])
        if index == 0:  # the reference, even where it never reaches the threshold
            reference = median
        result[label] = {"runs": runs, "median_first_iteration": median_or_none([r["first_iteration"] for r in runs]),
                         "median_seconds": median,
                         "ratio": None if median is None or not reference else round(median / reference, 3)}
    return {"threshold": threshold, "benchmark_scene": benchmark["scene"],
            "seconds_per_iteration": seconds, "groups": result}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--group", nargs="+", action="append", required=True, metavar=("LABEL", "RUN_DIR"),
                        help="a label and its run directories; the first group is the reference")
    parser.add_argument("--benchmark", default="results/benchmarks/recipes_plus.json")
    parser.add_argument("--threshold", type=float, default=0.9)
    parser.add_argument("--out", help="also write the JSON here")
    args = parser.parse_args(argv)
    groups = {}
    try:
        for label, *run_dirs in args.group:
            if not run_dirs:
                parser.error(f"--group {label}: expected a label and at least one run directory")
            groups[label] = [load_run(run_dir) for run_dir in run_dirs]
        benchmark = json.loads(Path(args.benchmark).read_text())
    except (OSError, ValueError, RunDirectoryError) as error:  # JSONDecodeError is a ValueError
        parser.error(str(error))
    if not isinstance(benchmark, dict) or not isinstance(benchmark.get("cases"), dict):
        parser.error(f"{args.benchmark}: not the output of benchmarks/recipes.py (no \"cases\")")
    if missing := missing_cases(groups, benchmark):
        parser.error(f"{args.benchmark} has no case {', '.join(missing)}: run benchmarks/recipes.py with "
                     f"--case {missing[0]}=METHOD[:KEY=VALUE...]")
    text = json.dumps(wall_clock(groups, benchmark, args.threshold), indent=1)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
