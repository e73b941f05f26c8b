"""Copy the small outputs of training runs into results/ and draw their pictures.

    python results/collect.py runs/labyrinth results/labyrinth --goals FetchPushLabyrinth-ghgg-s0 FetchPushLabyrinth-hgg-s0
    python results/collect.py runs/fetchpush_her results/fetchpush_her

For every run under RUNS it copies config.json and progress.csv to OUT/runs/<run>/, then writes OUT/curves.png
(median and IQR per method, the paper's curve overlaid), OUT/summary.json, and for the runs named with --goals
OUT/goals_<run>.png. For FetchPushLabyrinth it also writes OUT/goal_regions.csv: per run and iteration, the
fraction of exploration goals in the start pocket, pressed against the middle wall (start pocket, within 5 cm
of the wall's face), in the corridor, and in the goal pocket.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path

import numpy as np

from ghgg.plots import plot_curves, plot_goals
from ghgg.summary import find_runs, write_summary

# FetchPushLabyrinth in xy: walls x = 1.07 (left), y = 0.75 for x < 1.31 (middle), x = 1.33 for 0.55 < y < 0.95.
REGIONS = {
    "start_pocket": lambda x, y: (x > 1.09) & (x < 1.31) & (y > 0.77),
    "pressed_against_wall": lambda x, y: (x > 1.09) & (x < 1.31) & (y > 0.77) & (y < 0.82),
    "corridor": lambda x, y: x > 1.35,
    "goal_pocket": lambda x, y: (x > 1.09) & (x < 1.31) & (y < 0.73),
}


def goal_regions(run_dir: Path) -> list[dict[str, float]]:
    rows = []
    for path in sorted((run_dir / "goals").glob("*.npz")):
        with np.load(path) as data:
            goals = data["exploration_goals"]
            stopped = bool(data["stopped"])
        x, y = goals[:, 0], goals[:, 1]
        row = {"run": run_dir.name, "iteration": int(path.stem), "stopped": int(stopped)}
        row.update({name: float(np.mean(inside(x, y))) for name, inside in REGIONS.items()})
        rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--goals", nargs="*", default=[], help="run names whose exploration goals to draw")
    args = parser.parse_args()
    run_dirs = find_runs([args.runs])
    copies = []
    for run_dir in run_dirs:
        target = args.out / "runs" / run_dir.name
        target.mkdir(parents=True, exist_ok=True)
        for name in ("config.json", "progress.csv"):
            shutil.copy2(run_dir / name, target / name)
        copies.append(target)
    plot_curves(copies, args.out / "curves.png")
    write_summary(copies, args.out / "summary.json")
    for name in args.goals:
        plot_goals(args.runs / name, args.out / f"goals_{name}.png")
    labyrinth = [r for r in run_dirs if json.loads((r / "config.json").read_text())["scene_definition"]["name"]
                 == "FetchPushLabyrinth"]
    if labyrinth:
        rows = [row for run_dir in labyrinth for row in goal_regions(run_dir)]
        with open(args.out / "goal_regions.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    print(json.dumps({"runs": [str(r) for r in run_dirs], "out": str(args.out)}))


if __name__ == "__main__":
    main()
