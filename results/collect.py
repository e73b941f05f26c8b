"""Copy the small outputs of training runs into results/ and draw their pictures.

    python results/collect.py runs/labyrinth results/labyrinth --goals FetchPushLabyrinth-ghgg-s0 FetchPushLabyrinth-hgg-s0
    python results/collect.py runs/fetchpush_her results/fetchpush_her
    python results/collect.py runs/pick_obstacle_authors_field runs/pick_obstacle/FetchPickObstacle-hgg-s0 results/pick_obstacle

RUNS are sweep roots or single run directories, OUT the last path (give --goals after it). For every run under RUNS
it copies config.json and progress.csv to OUT/runs/<run>/ (refusing to replace a run collected there from another
configuration, as a same-named run of an earlier rule would), then writes OUT/curves.png
(median and IQR per method, the paper's curve overlaid) and OUT/summary.json from every run in OUT/runs/ (also
those collected earlier, whose checkpoints may be gone), and for the runs named with --goals
OUT/goals_<run>.png (and OUT/goals_<run>_side.png, heights, in scenes where the block can be lifted). For FetchPushLabyrinth
it also writes OUT/goal_regions.csv: per run and iteration, the
fraction of exploration goals in the start pocket, pressed against the middle wall (start pocket, within 5 cm
of the wall's face), in the corridor, and in the goal pocket; and OUT/block_paths.csv: per run and iteration, the
fraction of that iteration's episodes (from the run's replay chunks) in which the block was raised more than 2.5 cm
above the table, raised above the walls, fell off the table, reached the goal pocket from the start pocket by the
corridor, and reached it without passing the corridor (through or over the middle wall, which the physics must
not allow). A run's replay keeps only its last 200 iterations, so rows already in the two CSVs for runs or chunks
that are gone are kept: collect during a run to cover all of it. For scenes whose goals lie in the air it writes
OUT/goal_heights.csv: per run and iteration, the median and 90th percentile of the exploration goals' heights and
the share of them more than 2 cm above the block's resting height (goals that ask for a lift), kept the same way.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path

import numpy as np

from ghgg.analysis.plots import plot_curves, plot_goals
from ghgg.runs.rundir import load_run_config
from ghgg.envs.scenes import SCENES, TABLE_TOP_Z, GripperMode, Scene
from ghgg.analysis.summary import find_runs, write_summary

LABYRINTH = SCENES["FetchPushLabyrinth"]
MIDDLE_WALL, LEFT_WALL, RIGHT_WALL = LABYRINTH.obstacles  # y = 0.75 for x < 1.31; x = 1.07; x = 1.33
PRESSED_WITHIN = 0.05  # goals this close to the middle wall's face are "pressed against" it (m)
_between_side_walls = lambda x: (x > LEFT_WALL.high[0]) & (x < RIGHT_WALL.low[0])  # noqa: E731
REGIONS = {
    "start_pocket": lambda x, y: _between_side_walls(x) & (y > MIDDLE_WALL.high[1]),
    "pressed_against_wall": lambda x, y: _between_side_walls(x) & (y > MIDDLE_WALL.high[1])
    & (y < MIDDLE_WALL.high[1] + PRESSED_WITHIN),
    "corridor": lambda x, y: x > RIGHT_WALL.high[0],
    "goal_pocket": lambda x, y: _between_side_walls(x) & (y < MIDDLE_WALL.low[1]),
}

TABLE_TOP, BLOCK_HALF = TABLE_TOP_Z, LABYRINTH.object_half_size
WALL_TOP = max(float(wall.high[2]) for wall in LABYRINTH.obstacles)
RAISED_BY = 0.025  # a block centre this far above its resting height counts as raised (more than tilting)
RAISED_Z = TABLE_TOP + BLOCK_HALF + RAISED_BY
GOAL_RAISED_BY = 0.02  # an exploration goal this far above the block's resting height asks for a lift (m)


def block_paths(run_dir: Path) -> list[dict[str, float]]:
    rows = []
    for path in sorted((run_dir / "replay").glob("*.npz")):
        with np.load(path) as data:
            block = data["achieved_goal"]  # [episodes, T+1, 3]
        x, y, z = block[..., 0], block[..., 1], block[..., 2]
        started_in_pocket = REGIONS["start_pocket"](x[:, 0], y[:, 0])
        in_goal_pocket = REGIONS["goal_pocket"](x, y).any(axis=1) & (z > TABLE_TOP).all(axis=1)
        by_corridor = REGIONS["corridor"](x, y).any(axis=1)
        rows.append({
            "run": run_dir.name, "iteration": int(path.stem),
            "raised": float(np.mean(z.max(axis=1) > RAISED_Z)),
            "above_walls": float(np.mean(z.max(axis=1) > WALL_TOP + BLOCK_HALF)),
            "fell_off_table": float(np.mean(z.min(axis=1) < TABLE_TOP)),
            "goal_pocket_by_corridor": float(np.mean(started_in_pocket & in_goal_pocket & by_corridor)),
            "goal_pocket_not_by_corridor": float(np.mean(started_in_pocket & in_goal_pocket & ~by_corridor)),
        })
    return rows


def merge_rows(path: Path, new_rows: list[dict]) -> list[dict]:
    """new_rows plus the rows of an earlier CSV at `path` for (run, iteration) pairs not in new_rows."""
    rows = {(r["run"], int(r["iteration"])): r for r in new_rows}
    if path.exists():
        with open(path, newline="") as handle:
            for old in csv.DictReader(handle):
                rows.setdefault((old["run"], int(old["iteration"])), old)
    return [rows[key] for key in sorted(rows)]


def write_rows(path: Path, rows: list[dict]) -> None:
    if not rows:  # runs without goals or replay chunks (their checkpoints gone) add nothing
        return
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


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


def goals_in_the_air(scene: Scene) -> bool:
    return scene.goal.region().high[2] > TABLE_TOP + scene.object_half_size + RAISED_BY


def goal_heights(run_dir: Path, scene: Scene) -> list[dict[str, float]]:
    rest_height = scene.object_start.center[2]
    rows = []
    for path in sorted((run_dir / "goals").glob("*.npz")):
        with np.load(path) as data:
            heights = data["exploration_goals"][:, 2]
            stopped = bool(data["stopped"])
        rows.append({"run": run_dir.name, "iteration": int(path.stem), "stopped": int(stopped),
                     "median": round(float(np.median(heights)), 4),
                     "p90": round(float(np.quantile(heights, 0.9)), 4),
                     "raised": round(float(np.mean(heights > rest_height + GOAL_RAISED_BY)), 4)})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="sweep roots or run directories")
    parser.add_argument("out", type=Path)
    parser.add_argument("--goals", nargs="*", default=[], help="run names whose exploration goals to draw")
    args = parser.parse_args()
    run_dirs = find_runs(args.runs)
    by_name: dict[str, list[Path]] = {}
    for run_dir in run_dirs:
        by_name.setdefault(run_dir.name, []).append(run_dir)
    if clashes := [" ".join(map(str, dirs)) for dirs in by_name.values() if len(dirs) > 1]:
        parser.error("runs share a name, and each is copied to OUT/runs/<name>/: " + "; ".join(clashes))
    if missing := [name for name in args.goals if name not in by_name]:
        parser.error(f"--goals names no run under {' '.join(map(str, args.runs))}: {' '.join(missing)}")
    # (run, its copy in OUT), leaving out runs that are OUT/runs/ themselves (summarising a results folder)
    copies = [(run_dir, args.out / "runs" / run_dir.name) for run_dir in run_dirs
              if (args.out / "runs" / run_dir.name).resolve() != run_dir.resolve()]
    for run_dir, target in copies:
        if (target / "config.json").is_file() and \
                (target / "config.json").read_bytes() != (run_dir / "config.json").read_bytes():
            parser.error(f"{target} holds a run of another configuration than {run_dir}; move it away first")
    for run_dir, target in copies:
        target.mkdir(parents=True, exist_ok=True)
        for name in ("config.json", "progress.csv"):
            shutil.copy2(run_dir / name, target / name)
    # Runs collected in an earlier session stay in OUT/runs/ after their checkpoints are gone: count them too.
    scene_of = {run_dir: load_run_config(run_dir)[1] for run_dir in run_dirs}
    collected = find_runs([args.out / "runs"])
    plot_curves(collected, args.out / "curves.png")
    write_summary(collected, args.out / "summary.json")
    for name in args.goals:
        [run_dir] = by_name[name]  # names are unique, checked above
        plot_goals(run_dir, args.out / f"goals_{name}.png")
        scene = scene_of[run_dir]
        if goals_in_the_air(scene) or scene.gripper is GripperMode.FREE:  # heights matter where the block can be lifted
            plot_goals(run_dir, args.out / f"goals_{name}_side.png", view="side")
    labyrinth = [r for r in run_dirs if scene_of[r].name == "FetchPushLabyrinth"]
    if labyrinth:
        regions = merge_rows(args.out / "goal_regions.csv", [row for r in labyrinth for row in goal_regions(r)])
        write_rows(args.out / "goal_regions.csv", regions)
        paths = merge_rows(args.out / "block_paths.csv", [row for r in labyrinth for row in block_paths(r)])
        write_rows(args.out / "block_paths.csv", paths)
    lifting = [r for r in run_dirs if goals_in_the_air(scene_of[r])]
    if lifting:
        heights = merge_rows(args.out / "goal_heights.csv",
                             [row for r in lifting for row in goal_heights(r, scene_of[r])])
        write_rows(args.out / "goal_heights.csv", heights)
    print(json.dumps({"runs": [str(r) for r in run_dirs], "out": str(args.out)}))


if __name__ == "__main__":
    main()
