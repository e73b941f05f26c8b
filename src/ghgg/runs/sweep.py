"""`ghgg sweep`: grids of scenes × methods × seeds as `ghgg train` processes, here or on a Ray cluster.

Each run is one `ghgg train` process writing ROOT/<scene>-<method>-s<seed>/ (its log beside it, RUN_DIR.log).
A finished run is skipped and an unfinished one resumed (``--resume``), so a sweep is safe to start again at
any time. Two backends run the same commands (`cell_command`):

- local (`run_grids`): at most ``--jobs`` processes at once on this machine, each pinned to its share of the cores;
  they die with the sweep (however it ends), and a run another process trains is waited for, then decided again;
- ray (`run_grids_ray`): each run a Ray task asking for the CPUs it uses, on a local Ray instance or a cluster
  (``--address``). The task decides new / resume / done when it starts, on its node, so a task that Ray retries
  after its node died resumes the run from its last checkpoint. ROOT must be a path every node sees.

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

import ctypes
import os
import signal
import socket
import subprocess
import sys
import time
import tomllib
import warnings
from collections.abc import Iterator
from pathlib import Path

from ghgg.envs.checks import load_scene
from ghgg.runs.checkpoint import CheckpointError, GhggWarning
from ghgg.runs.interrupts import interrupts_deferred
from ghgg.runs.rundir import (
    RunDirectoryError,
    load_run_config,
    progress_lines,
    read_progress,
    run_in_use,
    run_name,
)
from ghgg.training.config import apply_overrides

PR_SET_PDEATHSIG = 1  # linux/prctl.h


def completed_iterations(run_dir: Path) -> int:
    """Complete rows in a run's progress.csv: a last row cut short by a kill does not count, so the run is resumed
    (which restores it). 0 when the file is missing or malformed: the resume then says what is wrong."""
    try:
        return len(progress_lines(run_dir / "progress.csv"))
    except RunDirectoryError:
        return 0


def log_path(run_dir: Path) -> Path:
    """RUN_DIR.log beside the run directory (a dot in the run's name is kept)."""
    return run_dir.with_name(run_dir.name + ".log")


def cell_command(scene_name: str, method: str, seed: int, iterations: int, root: Path, overrides: list[str],
                 threads: int = 2) -> tuple[Path, list[str] | None]:
    """(run directory, command) of one run as its directory is now: None when finished, else a new run or a resume."""
    run_dir = Path(root) / run_name(load_scene(scene_name).name, method, seed)
    base = [sys.executable, "-m", "ghgg.cli", "train", "--no-progress", "--iterations", str(iterations),
            "--threads", str(threads)]
    if (run_dir / "config.json").exists():
        warn_if_overrides_differ(run_dir, overrides)
        done = completed_iterations(run_dir) >= iterations
        return run_dir, None if done else base + ["--resume", str(run_dir)]
    return run_dir, base + ["--scene", scene_name, "--method", method, "--seed", str(seed), "--run-dir", str(run_dir),
                            *overrides]


def warn_if_overrides_differ(run_dir: Path, overrides: list[str]) -> None:
    """An existing run keeps the configuration it was created with: say so when the plan now asks for another."""
    if not overrides:
        return
    try:
        config = load_run_config(run_dir)[0]
    except (CheckpointError, RunDirectoryError, OSError, ValueError):
        return  # the resume reports what is wrong with it
    if apply_overrides(config, overrides) != config:
        warnings.warn(f"{run_dir} was created with other settings than {' '.join(overrides)}; it goes on with "
                      f"its own (config.json). To run the new settings, give the grid another root",
                      GhggWarning, stacklevel=2)


def grid_cells(grid: dict) -> Iterator[tuple[str, str, int]]:
    """(scene, method, seed) of each run of a grid, scene by scene; an unknown scene fails before its first run."""
    for scene_name in grid["scenes"]:
        load_scene(scene_name)
        for method in grid["methods"]:
            for seed in grid["seeds"]:
                yield scene_name, method, seed


def sweep_commands(scenes: list[str], methods: list[str], seeds: list[int], iterations: int, root: Path,
                   overrides: list[str], threads: int = 2) -> list[tuple[Path, list[str] | None]]:
    """(run directory, command) for each cell of the grid; command None when the run is finished."""
    grid = {"scenes": scenes, "methods": methods, "seeds": seeds}
    return [cell_command(scene_name, method, seed, iterations, root, overrides, threads)
            for scene_name, method, seed in list(grid_cells(grid))]  # every scene checked before any command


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


def run_grids(grids: list[dict], *, jobs: int) -> int:
    """Run the grid with at most `jobs` processes at once; logs go to RUN_DIR.log. Returns 1 if a run failed.

    With several jobs, each gets its own share of the CPU cores (pinned to them, its XLA and MuJoCo thread
    counts set to match), so that the runs do not compete for one another's cores. The trainers die with the sweep
    (SIGTERM when it ends, however it ends), and a run that another process trains is waited for, then decided
    again (finished, or resumed), not counted as failed.
    """
    if jobs < 1:
        raise ValueError(f"--jobs: expected >= 1, found {jobs}")
    cores = sorted(os.sched_getaffinity(0))
    share = max(1, len(cores) // jobs)
    slots = [set(cores[k * share:(k + 1) * share]) if len(cores) >= jobs else set(cores) for k in range(jobs)]
    cells = []
    for grid in grids:  # every grid checked before anything starts
        for scene_name, method, seed in list(grid_cells(grid)):
            args = (scene_name, method, seed, grid["iterations"], grid["root"], grid["overrides"], share)
            cells.append((args, *cell_command(*args)))
    start = time.monotonic()
    pending = []
    for args, run_dir, command in cells:
        if command is None:
            print(f"done     {run_dir}")
        else:
            run_dir.parent.mkdir(parents=True, exist_ok=True)
            pending.append((args, run_dir, command))
    skipped = len(cells) - len(pending)
    running: list[tuple[Path, subprocess.Popen, object, set[int]]] = []
    waited: set[Path] = set()
    failures = 0
    try:
        while pending or running:
            for item in list(pending):
                if len(running) >= jobs:
                    break
                args, run_dir, command = item
                if run_in_use(run_dir):
                    if run_dir not in waited:
                        print(f"waiting  {run_dir} (another process trains it; decided again when it ends)",
                              flush=True)
                        waited.add(run_dir)
                    continue
                pending.remove(item)
                if run_dir in waited:  # the other process may have finished it, or stopped it anywhere
                    _, command = cell_command(*args)
                    if command is None:
                        print(f"done     {run_dir}", flush=True)
                        skipped += 1
                        continue
                slot = next(s for s in slots if all(s is not r[3] for r in running))
                log = open(log_path(run_dir), "a")
                print(f"start    {run_dir} ({'resume' if '--resume' in command else 'new'})", flush=True)
                process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                           preexec_fn=_child_of_the_sweep(slot if jobs > 1 else None))
                running.append((run_dir, process, log, slot))
            time.sleep(1.0)
            for item in list(running):
                run_dir, process, log, _ = item
                if process.poll() is not None:
                    log.close()
                    running.remove(item)
                    status = "finished" if process.returncode == 0 else f"failed ({process.returncode})"
                    failures += process.returncode != 0
                    print(f"{status:8s} {run_dir} ({completed_iterations(run_dir)} iterations; log "
                          f"{log_path(run_dir)})", flush=True)
    finally:  # stopped (an interrupt, an error): the trainers stop with the sweep, at their next safe point
        with interrupts_deferred():  # a second interrupt must not leave some of them running
            _stop_children([process for _, process, _, _ in running])
    print(summary(len(cells), skipped, failures, time.monotonic() - start), flush=True)
    return 1 if failures else 0


def plan_status(grids: list[dict]) -> list[dict]:
    """Where each run of the grids stands, starting nothing: {run_dir, state, done, iterations, wall_s}.

    state: "done", "resume" (a run directory with fewer rows than asked), "new" (none yet) or "in use" (another
    process trains it now); wall_s: the seconds per iteration of its rows so far (None without rows), which is what
    an iteration costs in the queue it ran in."""
    rows = []
    for grid in grids:
        for scene_name, method, seed in list(grid_cells(grid)):
            run_dir = Path(grid["root"]) / run_name(load_scene(scene_name).name, method, seed)
            done = completed_iterations(run_dir)
            if not (run_dir / "config.json").exists():  # as cell_command decides it
                state = "new"
            elif run_in_use(run_dir):
                state = "in use"
            else:
                state = "done" if done >= grid["iterations"] else "resume"
            rows.append({"run_dir": run_dir, "state": state, "done": done, "iterations": grid["iterations"],
                         "wall_s": _mean_wall_s(run_dir) if done else None})
    return rows


def _mean_wall_s(run_dir: Path) -> float | None:
    try:
        wall = read_progress(run_dir)["wall_s"][1:]  # the first iteration compiles
    except (RunDirectoryError, KeyError, ValueError):
        return None
    return float(wall.mean()) if len(wall) else None


def print_plan_status(grids: list[dict], jobs: int) -> None:
    """One line per run (state, iterations done of asked), then what remains, with the time it takes at the seconds
    per iteration the grids' runs have taken so far, `jobs` at once."""
    rows = plan_status(grids)
    for row in rows:
        print(f"{row['state']:8s} {row['run_dir']} ({row['done']}/{row['iterations']} iterations)")
    remaining = [row for row in rows if row["state"] != "done"]
    left = sum(row["iterations"] - row["done"] for row in remaining)
    line = (f"sweep: {len(rows)} runs, {len(rows) - len(remaining)} done; {left} iterations to go in "
            f"{len(remaining)} runs")
    measured = [row["wall_s"] for row in rows if row["wall_s"] is not None]
    if left and measured:
        per_iteration = sum(measured) / len(measured)
        line += (f": about {left * per_iteration / max(1, jobs) / 3600:.1f} h with --jobs {jobs} at "
                 f"{per_iteration:.1f} s per iteration (the mean of its runs so far)")
    print(line)


CHILD_STOP_S = 60  # a trainer stops at the end of its iteration's save; one that takes longer is killed


def _stop_children(processes: list[subprocess.Popen]) -> None:
    for process in processes:
        if process.poll() is None:
            process.terminate()
    deadline = time.monotonic() + CHILD_STOP_S
    for process in processes:
        try:
            process.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _child_of_the_sweep(cores: set[int] | None):
    """The `preexec_fn` of a local sweep's trainer: die with the sweep (Linux prctl PDEATHSIG, SIGTERM: the
    trainer stops at a safe point), pinned to `cores` when given."""
    parent = os.getpid()

    def setup() -> None:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM))
        if os.getppid() != parent:  # the sweep died before prctl: nobody would send the signal
            os.kill(os.getpid(), signal.SIGTERM)
        if cores is not None:
            os.sched_setaffinity(0, cores)

    return setup


def summary(total: int, skipped: int, failed: int, seconds: float) -> str:
    """The sweep's last line."""
    return (f"sweep: {total} runs: {total - skipped - failed} finished now, {skipped} already done, {failed} failed; "
            f"{seconds / 60:.1f} min")


# ---------------------------------------------------------------------------------------------------- Ray

class BackendMissing(RuntimeError):
    """The chosen backend's library is not installed."""


def _die_with_parent() -> None:
    """In the child, before exec: be killed when the Ray worker that started it dies (Linux prctl PDEATHSIG).

    Otherwise a worker killed on a live node would leave its `ghgg train` running, holding the run's lock, and the
    retried task could not resume the run.
    """
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL))


def run_cell(scene_name: str, method: str, seed: int, iterations: int, root: str, overrides: list[str],
             threads: int) -> dict:
    """One run, as the body of a Ray task: decide new / resume / done now, run it, report.

    Deciding here rather than when the sweep is submitted is what makes Ray's retry after a lost node a resume.
    """
    run_dir, command = cell_command(scene_name, method, seed, iterations, Path(root), overrides, threads)
    if run_in_use(run_dir):  # e.g. a trainer of an earlier try whose worker is not gone yet: wait, then decide
        while run_in_use(run_dir):
            time.sleep(5.0)
        run_dir, command = cell_command(scene_name, method, seed, iterations, Path(root), overrides, threads)
    code = 0
    if command is not None:
        run_dir.parent.mkdir(parents=True, exist_ok=True)
        with open(log_path(run_dir), "a") as log:
            code = subprocess.run(command, stdout=log, stderr=subprocess.STDOUT, preexec_fn=_die_with_parent,
                                  check=False).returncode
    return {"run_dir": str(run_dir), "returncode": code, "iterations": completed_iterations(run_dir),
            "node": socket.gethostname()}


def run_grids_ray(grids: list[dict], *, address: str | None = None, cpus_per_run: int = 2,
                  max_retries: int = 3) -> int:
    """Run the grids as Ray tasks, one per unfinished run; returns 1 if a run failed.

    address: a running cluster to join ("auto", "HOST:6379" or "ray://HOST:10001"); None starts a local Ray
    instance on this machine, unless this process already called ``ray.init``. Each task asks for `cpus_per_run`
    CPUs and gives its `ghgg train` as many threads; Ray retries it up to `max_retries` times when its worker or
    node dies. Paths are made absolute here, so ROOT (and a .toml scene) must lie where every node sees them.
    """
    try:
        import ray
    except ImportError:
        raise BackendMissing("--backend ray: expected the ray package, found it not installed; "
                             "pip install 'ghgg[ray]'") from None
    if cpus_per_run < 1:
        raise ValueError(f"--cpus-per-run: expected an integer >= 1, found {cpus_per_run}")
    start = time.monotonic()
    cells = []
    for grid in grids:  # every grid checked before anything starts
        root = Path(grid["root"]).absolute()
        for scene_name, method, seed in list(grid_cells(grid)):
            scene_arg = str(Path(scene_name).absolute()) if scene_name.endswith(".toml") else scene_name
            args = (scene_arg, method, seed, grid["iterations"], str(root), list(grid["overrides"]), cpus_per_run)
            run_dir, command = cell_command(*args)
            cells.append((args, run_dir, command is None))
    for _, run_dir, done in cells:
        if done:
            print(f"done     {run_dir}")
    todo = [(args, run_dir) for args, run_dir, done in cells if not done]
    skipped = len(cells) - len(todo)
    if todo and not ray.is_initialized():
        ray.init(address=address, include_dashboard=False)
    task = ray.remote(num_cpus=cpus_per_run, max_retries=max_retries)(run_cell)
    running = {task.remote(*args): run_dir for args, run_dir in todo}
    print(f"sweep: {len(running)} runs submitted to Ray ({cpus_per_run} CPUs each), {skipped} already done",
          flush=True)
    failures = finished = 0
    while running:
        (ref,), _ = ray.wait(list(running), num_returns=1)
        run_dir = running.pop(ref)
        finished += 1
        try:
            result = ray.get(ref)
        except Exception as error:  # noqa: BLE001  (a task that failed for good: its node died max_retries times)
            failures += 1
            print(f"[{finished}/{len(todo)}] failed   {run_dir} ({type(error).__name__}; "
                  f"{completed_iterations(run_dir)} iterations; log {log_path(run_dir)})", flush=True)
            continue
        ok = result["returncode"] == 0
        failures += not ok
        status = "finished" if ok else f"failed ({result['returncode']})"
        print(f"[{finished}/{len(todo)}] {status:8s} {run_dir} ({result['iterations']} iterations on "
              f"{result['node']}; log {log_path(run_dir)})", flush=True)
    print(summary(len(cells), skipped, failures, time.monotonic() - start), flush=True)
    return 1 if failures else 0
