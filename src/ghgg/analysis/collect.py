"""The small outputs of training runs, gathered into a results folder, and the pictures and tables made from them.

    ghgg collect runs/labyrinth results/labyrinth --goals FetchPushLabyrinth-ghgg-s0 FetchPushLabyrinth-hgg-s0
    ghgg collect runs/pick_obstacle_authors_field runs/pick_obstacle/FetchPickObstacle-hgg-s0 results/pick_obstacle

RUNS are sweep roots or single run directories, OUT the last path (give --goals after it). For every run under RUNS
:func:`collect_runs` copies config.json, progress.csv and provenance.json (where the run wrote one; older runs did
not) to OUT/runs/<run>/, refusing to replace a run collected there from another configuration (as a same-named run
of an earlier rule would); a run extended since it was collected (`--resume RUN --iterations N`) replaces its
copy. Then, from every run in OUT/runs/ (also those collected earlier, whose checkpoints may be gone), it writes
OUT/curves.png (median and IQR per method, the paper's curve overlaid) and OUT/summary.json; for the runs named
with --goals OUT/goals_<run>.png (and OUT/goals_<run>_side.png, heights, in scenes where the block can be
lifted).

For FetchPushLabyrinth runs it also writes OUT/goal_regions.csv and OUT/block_paths.csv
(`ghgg.analysis.diagnostics.goal_regions` and `block_paths`, per run and iteration), and for scenes whose goals lie
in the air OUT/goal_heights.csv (`goal_heights`). A run keeps only its last 200 iterations of replay, and its goals
go with its checkpoints, so rows already in these CSV files for runs or iterations no longer there are kept:
collect during a run to cover all of it.
"""

from __future__ import annotations

import csv
import json
import shutil
from collections.abc import Sequence
from pathlib import Path

from ghgg.analysis.diagnostics import block_paths, goal_heights, goal_regions, goals_in_the_air
from ghgg.analysis.plots import plot_curves, plot_goals
from ghgg.analysis.summary import find_runs, write_summary
from ghgg.envs.scenes import GripperMode
from ghgg.runs.rundir import load_run_config
from ghgg.runs.sweep import completed_iterations

__all__ = ["COPIED_FILES", "collect_runs", "merge_rows", "unfinished_runs", "write_rows"]

COPIED_FILES = ("config.json", "progress.csv", "provenance.json")
"""What of a run is kept in OUT/runs/<run>/; provenance.json only where the run wrote one."""


def merge_rows(path: Path, new_rows: list[dict]) -> list[dict]:
    """`new_rows` plus the rows of an earlier CSV at `path` for (run, iteration) pairs not in `new_rows`."""
    rows = {(r["run"], int(r["iteration"])): r for r in new_rows}
    if path.exists():
        with open(path, newline="") as handle:
            for old in csv.DictReader(handle):
                rows.setdefault((old["run"], int(old["iteration"])), old)
    return [rows[key] for key in sorted(rows)]


def write_rows(path: Path, rows: list[dict]) -> bool:
    """Write `rows` as CSV (columns from the first row); False, writing nothing, when there are none (runs
    without goals or replay chunks, their checkpoints gone, add nothing)."""
    if not rows:
        return False
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return True


def unfinished_runs(runs: Sequence[str | Path]) -> list[tuple[Path, int, int]]:
    """(run directory, iterations done, iterations planned) of each run under `runs` short of its config's length:
    collecting one is allowed (its replay-derived rows are kept), and its summary will change when it goes on."""
    short = []
    for run_dir in find_runs(runs):
        done, planned = completed_iterations(run_dir), load_run_config(run_dir)[0].iterations
        if done < planned:
            short.append((run_dir, done, planned))
    return short


def _same_run(collected: Path, run_dir: Path) -> bool:
    """Whether the run collected at `collected` is `run_dir`, or an earlier stretch of it: a run extended with
    `ghgg train --resume RUN --iterations N` has a larger config.iterations and more rows of progress, its earlier
    rows unchanged."""
    if (collected / "config.json").read_bytes() == (run_dir / "config.json").read_bytes():
        return True
    configs = [json.loads((folder / "config.json").read_text()) for folder in (collected, run_dir)]
    for config in configs:
        if isinstance(config.get("config"), dict):
            config["config"].pop("iterations", None)
    if configs[0] != configs[1] or not (collected / "progress.csv").is_file():
        return False
    earlier = (collected / "progress.csv").read_text().splitlines()
    return (run_dir / "progress.csv").read_text().splitlines()[:len(earlier)] == earlier


def collect_runs(runs: Sequence[str | Path], out: str | Path, goals: Sequence[str] = ()) -> list[Path]:
    """Gather the runs under `runs` into the results folder `out` (see the module docstring).

    Returns:
        The paths written: each copied run folder, then the pictures, the summary and the CSV files.

    Raises:
        ValueError: two runs share a name, --goals names no run, or OUT/runs/<run> holds a run of another
            configuration; nothing is written then.
    """
    out = Path(out)
    run_dirs = find_runs(runs)
    by_name: dict[str, list[Path]] = {}
    for run_dir in run_dirs:
        by_name.setdefault(run_dir.name, []).append(run_dir)
    if clashes := [" ".join(map(str, dirs)) for dirs in by_name.values() if len(dirs) > 1]:
        raise ValueError("runs share a name, and each is copied to OUT/runs/<name>/: " + "; ".join(clashes))
    if missing := [name for name in goals if name not in by_name]:
        raise ValueError(f"--goals names no run under {' '.join(map(str, runs))}: {' '.join(missing)}")
    # (run, its copy in OUT), leaving out runs that are OUT/runs/ themselves (summarising a results folder)
    copies = [(run_dir, out / "runs" / run_dir.name) for run_dir in run_dirs
              if (out / "runs" / run_dir.name).resolve() != run_dir.resolve()]
    for run_dir, target in copies:
        if (target / "config.json").is_file() and not _same_run(target, run_dir):
            raise ValueError(f"{target} holds a run of another configuration than {run_dir}; move it away first")
    written: list[Path] = []
    for run_dir, target in copies:
        target.mkdir(parents=True, exist_ok=True)
        for name in COPIED_FILES:
            if (run_dir / name).is_file():
                shutil.copy2(run_dir / name, target / name)
        written.append(target)
    # Runs collected in an earlier session stay in OUT/runs/ after their checkpoints are gone: count them too.
    scene_of = {run_dir: load_run_config(run_dir)[1] for run_dir in run_dirs}
    collected = find_runs([out / "runs"])
    written.append(plot_curves(collected, out / "curves.png"))
    write_summary(collected, out / "summary.json")
    written.append(out / "summary.json")
    for name in goals:
        [run_dir] = by_name[name]  # names are unique, checked above
        written.append(plot_goals(run_dir, out / f"goals_{name}.png"))
        scene = scene_of[run_dir]
        if goals_in_the_air(scene) or scene.gripper is GripperMode.FREE:  # heights matter where it can be lifted
            written.append(plot_goals(run_dir, out / f"goals_{name}_side.png", view="side"))
    tables = []
    labyrinth = [r for r in run_dirs if scene_of[r].name == "FetchPushLabyrinth"]
    if labyrinth:
        tables.append(("goal_regions.csv", [row for r in labyrinth for row in goal_regions(r)]))
        tables.append(("block_paths.csv", [row for r in labyrinth for row in block_paths(r)]))
    lifting = [r for r in run_dirs if goals_in_the_air(scene_of[r])]
    if lifting:
        tables.append(("goal_heights.csv", [row for r in lifting for row in goal_heights(r, scene_of[r])]))
    for name, rows in tables:
        if write_rows(out / name, merge_rows(out / name, rows)):
            written.append(out / name)
    return written
