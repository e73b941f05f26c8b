"""Compare G-HGG runs that differ only in their rollout schedule (`rollout_batch`) on one picture and in JSON.

    python results/compare_schedules.py results/labyrinth/gripper_above_start/runs/FetchPushLabyrinth-ghgg-s* \
        results/labyrinth_schedule/runs/FetchPushLabyrinth-ghgg-s0 --out results/labyrinth_schedule/schedules.png

Each run is drawn on its own (5-iteration centred moving average of its test success), coloured by its
`rollout_batch`, with the paper's median for the scene and method; the JSON printed gives per run the seed,
rollout_batch, stop iteration, the first iteration where test success reaches 0.05 (unsmoothed) and where
the smoothed curve reaches 0.5 / 0.8 / 0.9, and the smoothed value at iterations 100, 150, 200, 250, 300.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from compare_groups import finish  # noqa: E402

from ghgg.analysis.plots import METHOD_LABELS  # noqa: E402
from ghgg.analysis.summary import THRESHOLDS, first_reaching, load_run, moving_average, paper_curve  # noqa: E402
from ghgg.runs.rundir import load_run_config  # noqa: E402

# Blues for the default schedule, reds for the authors' one; a shade per run.
SHADES = {50: ["#08519c", "#4292c6", "#9ecae1"], 1: ["#d62728", "#fb6a4a", "#fcae91"]}
CHECKPOINTS = (100, 150, 200, 250, 300)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    figure, ax = plt.subplots(figsize=(8, 5), layout="constrained")
    runs = [load_run(run_dir) for run_dir in args.runs]
    rows = []
    for run_dir, run in zip(args.runs, runs):
        rollout_batch = load_run_config(run_dir)[0].rollout_batch
        smoothed = moving_average(run.test_success)
        by_iteration = dict(zip(run.iterations.tolist(), smoothed.tolist()))
        rows.append({"run": run_dir.name, "seed": run.seed, "rollout_batch": rollout_batch,
                     "iterations": int(run.iterations[-1]), "stop_iteration": run.stop_iteration or None,
                     "first_0.05": first_reaching(run.iterations, run.test_success, 0.05),
                     **{f"first_{t:g}": first_reaching(run.iterations, smoothed, t) for t in THRESHOLDS},
                     **{f"at_{i}": round(by_iteration[i], 3) for i in CHECKPOINTS if i in by_iteration}})
        shades = SHADES.get(rollout_batch, ["#777777"])
        shade = shades[sum(r["rollout_batch"] == rollout_batch for r in rows[:-1]) % len(shades)]
        ax.plot(run.iterations, smoothed, color=shade, lw=2.0 if rollout_batch == 1 else 1.3,
                label=f"seed {run.seed}, rollout_batch={rollout_batch}")
    scene, method = runs[0].scene, runs[0].method
    paper = paper_curve(scene, method)
    if paper is not None:
        ax.plot(paper["iteration"], paper["median"], "k--", lw=1.5, label="paper, median of 5")
    ax.set(xlabel="iteration", ylabel="test success rate (5-iteration moving average)", ylim=(-0.02, 1.02),
           xlim=(0, max(r["iterations"] for r in rows)),
           title=f"{scene} · {METHOD_LABELS.get(method, method)} · rollout schedules")
    finish(figure, ax, args.out, rows)


if __name__ == "__main__":
    main()
