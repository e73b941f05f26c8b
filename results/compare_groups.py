"""Compare groups of runs of one scene and method (e.g. before and after a correction) on one picture and in JSON.

    python results/compare_groups.py --out results/labyrinth/old_vs_new.png \
        --group "before: gripper above the start, clip(r + γQ')" results/labyrinth/gripper_above_start/runs/FetchPushLabyrinth-ghgg-s* \
        --group "authors' start and critic target" results/labyrinth/runs/FetchPushLabyrinth-ghgg-s*

Each group is drawn as its median over seeds with the 25-75 % band (both smoothed as in `ghgg.analysis.summary`), with
the paper's median and band; the JSON printed gives per group the seeds, the first iterations at 0.5 / 0.8 / 0.9
of the smoothed median, and the smoothed median at iterations 100, 150, 200, 250, 300.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ghgg.analysis.plots import METHOD_LABELS  # noqa: E402
from ghgg.analysis.summary import (SMOOTH_WINDOW, THRESHOLDS, CurveGroup, first_reaching, load_run,  # noqa: E402
                          moving_average, paper_curve)

COLORS = ["#9e9e9e", "#1f77b4", "#d62728", "#2ca02c"]
CHECKPOINTS = (100, 150, 200, 250, 300)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--group", nargs="+", action="append", required=True, metavar=("LABEL", "RUN_DIR"),
                        help="a label and its run directories; repeat for each group")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    figure, ax = plt.subplots(figsize=(8, 5), layout="constrained")
    rows = []
    for color, (label, *run_dirs) in zip(COLORS, args.group):
        if not run_dirs:
            parser.error(f"--group {label!r}: give its run directories after the label")
        runs = [load_run(Path(r)) for r in run_dirs]
        if len({(r.scene, r.method) for r in runs}) != 1:
            parser.error(f"--group {label!r}: the runs must share one scene and method")
        group = CurveGroup(runs[0].scene, runs[0].method, runs, SMOOTH_WINDOW)
        by_iteration = dict(zip(group.iterations.tolist(), group.median.tolist()))
        rows.append({"group": label, "seeds": group.seeds, "iterations": group.completed,
                     **{f"first_{t:g}": first_reaching(group.iterations, group.median, t) for t in THRESHOLDS},
                     **{f"at_{i}": round(by_iteration[i], 3) for i in CHECKPOINTS if i in by_iteration}})
        ax.fill_between(group.iterations, group.q25, group.q75, color=color, alpha=0.2, lw=0)
        ax.plot(group.iterations, group.median, color=color, lw=2.0,
                label=f"{label} (median of {len(runs)})")
    scene, method = group.scene, group.method
    paper = paper_curve(scene, method)
    if paper is not None:
        q25, q75 = (moving_average(paper[k]) for k in ("q25", "q75"))
        ax.fill_between(paper["iteration"], q25, q75, color="black", alpha=0.08, lw=0)
        ax.plot(paper["iteration"], moving_average(paper["median"]), "k--", lw=1.4, label="paper (median of 5)")
    ax.set(xlabel="iteration (50 episodes)", ylabel="test success (smoothed median, 25–75 % band)",
           ylim=(-0.02, 1.02), xlim=(0, max(r["iterations"] for r in rows)),
           title=f"{scene} · {METHOD_LABELS.get(method, method)}")
    finish(figure, ax, args.out, rows)


def finish(figure, ax, out: Path, rows: list[dict]) -> None:
    """Grid, legend, save the figure to `out`, print the rows as JSON (shared with compare_schedules.py)."""
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
