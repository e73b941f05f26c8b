"""`ghgg sweep`: grids of scenes × methods × seeds as local `ghgg train` processes.

A plan file (TOML) lists several grids that share one queue, run in the order given::

    [[grid]]
    scenes = ["FetchPushLabyrinth"]
    methods = ["ghgg"]
    seeds = [0, 1, 2]
    iterations = 300
    root = "runs/labyrinth"
    overrides = []            # optional KEY=VALUE strings
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

from ghgg.scenes import load_scene


def completed_iterations(run_dir: Path) -> int:
    """Rows in a run's progress.csv (0 when it has none)."""
    path = run_dir / "progress.csv"
    if not path.exists():
        return 0
    return max(0, sum(1 for line in path.read_text().splitlines() if line.strip()) - 1)


def sweep_commands(scenes: list[str], methods: list[str], seeds: list[int], iterations: int, root: Path,
                   overrides: list[str], threads: int = 2) -> list[tuple[Path, list[str] | None]]:
    """(run directory, command) for each cell of the grid; command None when the run is finished."""
    cells = []
    for scene_name in scenes:
        scene = load_scene(scene_name)  # fail before starting anything on a bad name
        for method in methods:
            for seed in seeds:
                run_dir = root / f"{scene.name}-{method}-s{seed}"
                base = [sys.executable, "-m", "ghgg.cli", "train", "--no-progress", "--iterations", str(iterations),
                        "--threads", str(threads)]
                if (run_dir / "config.json").exists():
                    done = completed_iterations(run_dir) >= iterations
                    cells.append((run_dir, None if done else base + ["--resume", str(run_dir)]))
                else:
                    cells.append((run_dir, base + ["--scene", scene_name, "--method", method, "--seed", str(seed),
                                                   "--run-dir", str(run_dir), *overrides]))
    return cells


PLAN_KEYS = {"scenes", "methods", "seeds", "iterations", "root", "overrides"}


def read_plan(path: Path) -> list[dict]:
    """The grids of a plan file, each {scenes, methods, seeds, iterations, root: Path, overrides}."""
    try:
        raw = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"plan {path}: {error}") from None
    grids = raw.get("grid")
    if not isinstance(grids, list) or not grids or set(raw) != {"grid"}:
        raise ValueError(f"plan {path}: expected one or more [[grid]] tables and nothing else")
    out = []
    for i, grid in enumerate(grids):
        where = f"plan {path}: grid[{i}]"
        unknown, missing = set(grid) - PLAN_KEYS, PLAN_KEYS - {"overrides"} - set(grid)
        if unknown or missing:
            raise ValueError(f"{where}: unknown keys {sorted(unknown)}, missing keys {sorted(missing)}; "
                             f"the keys are {sorted(PLAN_KEYS)}")
        for key in ("scenes", "methods", "seeds"):
            if not isinstance(grid[key], list) or not grid[key]:
                raise ValueError(f"{where}.{key}: expected a non-empty list, found {grid[key]!r}")
        if not all(isinstance(seed, int) for seed in grid["seeds"]):
            raise ValueError(f"{where}.seeds: expected integers, found {grid['seeds']!r}")
        if not isinstance(grid["iterations"], int) or grid["iterations"] < 1:
            raise ValueError(f"{where}.iterations: expected an integer >= 1, found {grid['iterations']!r}")
        out.append({**grid, "root": Path(grid["root"]), "overrides": list(grid.get("overrides", []))})
    return out


def run_sweep(*, scenes: list[str], methods: list[str], seeds: list[int], iterations: int, root: Path, jobs: int,
              overrides: list[str]) -> int:
    """One grid; see `run_grids`."""
    return run_grids([{"scenes": scenes, "methods": methods, "seeds": seeds, "iterations": iterations,
                       "root": root, "overrides": overrides}], jobs=jobs)


def run_grids(grids: list[dict], *, jobs: int) -> int:
    """Run the grid with at most `jobs` processes at once; logs go to RUN_DIR.log. Returns 1 if a run failed.

    With several jobs, each gets its own share of the CPU cores (pinned to them, its XLA and MuJoCo thread
    counts set to match), so that the runs do not compete for one another's cores.
    """
    if jobs < 1:
        raise ValueError(f"--jobs: expected >= 1, found {jobs}")
    cores = sorted(os.sched_getaffinity(0))
    share = max(1, len(cores) // jobs)
    slots = [set(cores[k * share:(k + 1) * share]) if len(cores) >= jobs else set(cores) for k in range(jobs)]
    cells = [cell for grid in grids for cell in sweep_commands(
        grid["scenes"], grid["methods"], grid["seeds"], grid["iterations"], grid["root"], grid["overrides"],
        threads=share)]  # every grid checked before anything starts
    pending = []
    for run_dir, command in cells:
        if command is None:
            print(f"done     {run_dir}")
        else:
            run_dir.parent.mkdir(parents=True, exist_ok=True)
            pending.append((run_dir, command))
    running: list[tuple[Path, subprocess.Popen, object, set[int]]] = []
    failures = 0
    while pending or running:
        while pending and len(running) < jobs:
            run_dir, command = pending.pop(0)
            slot = next(s for s in slots if all(s is not r[3] for r in running))
            log = open(run_dir.with_suffix(".log"), "a")
            print(f"start    {run_dir} ({'resume' if '--resume' in command else 'new'})", flush=True)
            pin = (lambda: os.sched_setaffinity(0, slot)) if jobs > 1 else None
            process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, preexec_fn=pin)
            running.append((run_dir, process, log, slot))
        time.sleep(1.0)
        for item in list(running):
            run_dir, process, log, _ = item
            if process.poll() is not None:
                log.close()
                running.remove(item)
                status = "finished" if process.returncode == 0 else f"failed ({process.returncode})"
                failures += process.returncode != 0
                print(f"{status:8s} {run_dir} ({completed_iterations(run_dir)} iterations; log {run_dir}.log)",
                      flush=True)
    return 1 if failures else 0
