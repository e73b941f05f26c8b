"""A run directory, read and written: its layout, its creation and lock, progress.csv, config.json, checkpoints.

Layout::

    config.json        resolved configuration, including the full scene definition
    provenance.json    what made the run: git commit (and whether the tree was dirty), versions, machine; one entry
                       per process that trained it (`record_provenance`)
    progress.csv       one row per iteration (`PROGRESS_COLUMNS`)
    goals/NNNNNN.npz   target and exploration goals of each iteration
    replay/NNNNNN.npz  the episodes of each iteration still in the replay buffer (for resuming)
    distance/NNNNNN.npz  LD-HGG only: its learned distance at some iterations (`ghgg plot distance`)
    checkpoint/        agent, curriculum, loop state, manifest (sizes, hashes, library versions)
    best/              the agent of the best test success so far (same manifest)
    tensorboard/       TensorBoard events, with tensorboard=true

The process training a run holds a lock on the directory itself (`RunLock`), so no file in it can be deleted to
let a second process train it, and nothing is left behind when the process ends.

Crash safety: a new run directory is built under a hidden temporary name and renamed into place
(`create_run_dir`), so it either exists complete or not at all. Checkpoint directories are replaced by renames
(`ghgg.runs.checkpoint`); `ghgg.training.loop.Trainer.resume` continues from the newest complete one, after
`refuse_lost_iterations` has made sure that no file shows iterations beyond it.

Everything that reads runs (summaries, pictures, videos, `ghgg eval`) reads them through this module; it knows
nothing of training.
"""

from __future__ import annotations

import csv
import fcntl
import hashlib
import io
import json
import os
import shutil
import socket
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

from ghgg import __version__
from ghgg.envs.scenes import Scene, scene_from_dict, scene_to_dict
from ghgg.runs.checkpoint import (
    CheckpointError,
    Snapshot,
    atomic_write,
    complete_manifest,
    cpu_identity,
    library_versions,
    newest_complete,
    read_json,
    read_newest_complete,
    write_json,
)
from ghgg.runs.interrupts import interrupts_deferred
from ghgg.runs.migrations import as_written, with_paper_settings, without_later_defaults
from ghgg.training.config import TrainConfig, config_from_dict, config_to_dict

CHECKPOINT_FORMAT = 2  # 2: AgentHParams.clip_sum
# config.json's meaning: 2 added agent.target_clip (default next_value; before: the clipped sum) and made HGG stop
# at the scene's δ_stop when curriculum.stop_fraction is None (before: HGG never stopped). Older files are read
# with the meaning they were written with (`_as_written`).
CONFIG_FORMAT = 2
PROVENANCE_FILE = "provenance.json"
SOURCE_COMMIT_VARIABLE = "GHGG_SOURCE_COMMIT"
"""Names the commit of a copy of ghgg's sources that is no git checkout (experiments/run_all.sh sets it)."""

PROGRESS_COLUMNS = (
    "iteration", "episodes", "env_steps", "test_success", "explore_success", "critic_loss", "actor_loss",
    "q_mean", "close_fraction", "goals_stopped", "wall_s", "sim_s", "update_s", "eval_s", "curriculum_s",
)
TIMING_COLUMNS = ("wall_s", "sim_s", "update_s", "eval_s", "curriculum_s")
CHECKPOINTS = ("checkpoint", "best")  # what `which` names: "latest" is checkpoint/


class RunDirectoryError(RuntimeError):
    """The run directory cannot be used as asked (it exists, or it is not a run)."""


def config_hash(config: TrainConfig) -> str:
    """Identity of a run's configuration; `iterations` may grow on resume, so it is left out."""
    raw = without_later_defaults({k: v for k, v in config_to_dict(config).items() if k != "iterations"})
    return hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()


# --------------------------------------------------------------------------------------------- config.json

def load_run_config(run_dir: Path) -> tuple[TrainConfig, Scene]:
    """The config and scene a run directory was created with."""
    run_dir = Path(run_dir)
    if not run_dir.exists():
        raise RunDirectoryError(f"{run_dir} does not exist")
    if not (run_dir / "config.json").is_file():
        raise RunDirectoryError(f"{run_dir} is not a ghgg run directory (no config.json)")
    raw = read_json(run_dir / "config.json")
    if not (isinstance(raw, dict) and isinstance(raw.get("config"), dict)
            and isinstance(raw.get("scene_definition"), dict)):
        found = (f"keys {sorted(raw)}" if isinstance(raw, dict) else f"a JSON {type(raw).__name__}")
        raise CheckpointError(f"{run_dir / 'config.json'}: expected an object with the tables config and "
                              f"scene_definition (as ghgg writes it), found {found}. Fix: restore the file from a "
                              f"backup, or start the run again")
    if raw.get("config_format", 1) not in range(1, CONFIG_FORMAT + 1):
        raise CheckpointError(f"{run_dir / 'config.json'}: config format {raw.get('config_format')!r}, this ghgg "
                              f"({__version__}) reads 1-{CONFIG_FORMAT}: it was written by a newer ghgg")
    try:
        config = config_from_dict(TrainConfig, as_written(raw["config"], raw.get("config_format", 1)))
        scene = scene_from_dict(with_paper_settings(raw["scene_definition"]))
    except (KeyError, ValueError) as error:
        raise CheckpointError(f"{run_dir / 'config.json'} does not describe a run of this ghgg version "
                              f"({__version__}): {error}") from error
    return config, scene


def set_run_iterations(run_dir: Path, iterations: int) -> None:
    """Record a new iteration count in config.json (`ghgg train --resume RUN --iterations N`)."""
    raw = read_json(Path(run_dir) / "config.json")
    raw["config"]["iterations"] = iterations
    write_json(Path(run_dir) / "config.json", raw)


# ------------------------------------------------------------------------------------------- creation, lock

def run_name(scene_name: str, method: str, seed: int, *, other_fix: str = "") -> str:
    """A run directory's default name, <scene>-<method>-s<seed>; refused unless it is a plain file name (a scene
    named "../../escape" would put the run outside the folder it is meant for). other_fix: a second way out."""
    name = f"{scene_name}-{method}-s{seed}"
    if Path(name).name != name or "/" in name or "\\" in name or name.startswith(".") or "\0" in name:
        raise RunDirectoryError(
            f"scene name {scene_name!r}: expected a plain file name (no '/' or '\\', not starting with '.') to name "
            f"its run directories after, found one that makes {name!r}. Fix: rename the scene (the name field of "
            f"its .toml file){other_fix}")
    return name


class RunLock:
    """The run directory itself, locked (flock on its own descriptor) while a process trains the run, so that two
    processes never write one run.

    A lock file could be deleted, and the next process would lock a new file of the same name; the directory cannot
    be replaced without moving everything in it, and `verify` (before every save) notices even that. A finished run
    holds nothing that looks stale: the lock ends with the process.
    """

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = Path(run_dir)
        try:
            self._descriptor: int | None = os.open(self.run_dir, os.O_RDONLY | os.O_DIRECTORY)
        except FileNotFoundError:
            raise RunDirectoryError(f"{run_dir} does not exist") from None
        try:
            fcntl.flock(self._descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.release()
            raise RunDirectoryError(f"{run_dir} is being trained by another process") from None
        try:
            self._take_earlier_lock_file()
            self.verify()
        except BaseException:
            self.release()
            raise

    def _take_earlier_lock_file(self) -> None:
        """RUN/lock, which earlier ghgg versions locked instead: refused while one of them trains the run, else
        removed (it would only look stale)."""
        try:
            descriptor = os.open(self.run_dir / "lock", os.O_RDONLY)
        except FileNotFoundError:
            return
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
            (self.run_dir / "lock").unlink()
        except BlockingIOError:
            raise RunDirectoryError(f"{self.run_dir} is being trained by another process (an earlier ghgg, which "
                                    f"holds {self.run_dir / 'lock'})") from None
        finally:
            os.close(descriptor)

    def renamed(self, run_dir: Path) -> None:
        """The locked directory now has this name (a rename keeps the lock)."""
        self.run_dir = Path(run_dir)
        self.verify()

    def verify(self) -> None:
        """Raise RunDirectoryError unless the run directory's name still names the locked directory."""
        try:
            named = os.stat(self.run_dir)
        except FileNotFoundError:
            named = None
        held = os.fstat(self._descriptor)
        if named is None or (named.st_dev, named.st_ino) != (held.st_dev, held.st_ino):
            raise RunDirectoryError(
                f"{self.run_dir} was {'removed' if named is None else 'replaced by another directory'} while this "
                f"process held it; stopped before writing into it, so that no two processes write one run. Fix: "
                f"put the run directory back, or resume the one now there with `ghgg train --resume {self.run_dir}`")

    def release(self) -> None:
        if self._descriptor is not None:
            os.close(self._descriptor)
            self._descriptor = None

    def __del__(self) -> None:  # a run dropped without close() (a library user's) lets go of its directory too
        if getattr(self, "_descriptor", None) is not None:
            self.release()


def run_in_use(run_dir: Path) -> bool:
    """Whether a process trains the run now (holds its RunLock, or an earlier ghgg's RUN/lock)."""
    try:
        RunLock(run_dir).release()
    except RunDirectoryError:
        return Path(run_dir).is_dir()
    return False


def refuse_existing(run_dir: Path) -> None:
    """Raise RunDirectoryError when run_dir exists, saying how to continue it or what else to do."""
    if run_dir.exists() or run_dir.is_symlink():
        hint = (f"continue it with `ghgg train --resume {run_dir}` or choose another --run-dir"
                if (run_dir / "config.json").is_file() else
                "it is not a ghgg run (no config.json): choose another --run-dir, or delete it if it is yours")
        raise RunDirectoryError(f"run directory {run_dir} already exists; {hint}")


def create_run_dir(run_dir: Path, config: TrainConfig, scene: Scene) -> RunLock:
    """Make a new run directory holding config.json, the progress.csv header and empty goals/ and replay/, and
    return its lock, held.

    The directory is built under a hidden temporary name beside it and renamed into place: it appears complete
    or not at all, and of two processes creating it at once one gets the "already exists" error.
    """
    run_dir = Path(run_dir)
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    _remove_abandoned_stagings(run_dir)
    staging = run_dir.with_name(f".{run_dir.name}.creating-{os.getpid()}-{os.urandom(4).hex()}")
    lock = None
    try:
        with interrupts_deferred():  # an interrupt lets the creation finish: the run is whole, and resumable
            staging.mkdir()
            lock = RunLock(staging)  # first, so that a creation in progress is never taken for an abandoned one
            for sub in ("goals", "replay"):
                (staging / sub).mkdir()
            write_json(staging / "config.json", {"ghgg_version": __version__, "config_format": CONFIG_FORMAT,
                                                 "config": config_to_dict(config),
                                                 "scene_definition": scene_to_dict(scene)})
            write_text(staging / "progress.csv", csv_line(PROGRESS_COLUMNS))
            record_provenance(staging, iteration=0)
            try:
                os.rename(staging, run_dir)
            except OSError:  # another process created run_dir after the check above
                raise RunDirectoryError(f"run directory {run_dir} already exists (created by another process "
                                        f"just now); choose another --run-dir") from None
            lock.renamed(run_dir)
    except BaseException as error:
        if lock is not None:
            lock.release()  # as the end of a killed process would
        if isinstance(error, Exception):  # an error, not a kill: nothing to leave behind
            shutil.rmtree(staging, ignore_errors=True)
        raise
    return lock


def source_commit() -> tuple[str | None, bool | None]:
    """The git commit of the ghgg sources this process runs and whether they have uncommitted changes: from
    $GHGG_SOURCE_COMMIT where it is set (an exported copy of a commit, clean), else from the checkout whose tracked
    files the package is, else (None, None)."""
    commit = os.environ.get(SOURCE_COMMIT_VARIABLE, "").strip()
    if commit:
        return commit, False
    package = Path(__file__).resolve().parents[1]

    def git(*arguments: str) -> str:
        return subprocess.run(["git", "-C", str(package), *arguments], capture_output=True, text=True, timeout=10,
                              check=True).stdout.strip()
    try:
        if not git("ls-files", "--", "__init__.py"):  # a copy inside some other checkout (ignored there)
            return None, None
        return git("rev-parse", "HEAD"), bool(git("status", "--porcelain", "--untracked-files=no", "--", "."))
    except (OSError, subprocess.SubprocessError):  # no git, or not a checkout
        return None, None


def provenance() -> dict[str, Any]:
    """What this process is: ghgg's commit and version, the libraries' versions, the host, processor and cores."""
    commit, dirty = source_commit()
    return {"commit": commit, "dirty": dirty, "ghgg_version": __version__, "host": socket.gethostname(),
            "cpu": cpu_identity(), "cores": os.cpu_count(), "versions": library_versions()}


def record_provenance(run_dir: Path, iteration: int) -> None:
    """Add this process to run_dir's provenance.json as one that trains it from `iteration` on.

    The top-level fields describe the process that created the run (absent for a run created before ghgg wrote
    this file); ``sessions`` lists every process that trained it, with the iteration it started from, so that a
    run resumed with other code or on another machine says so.
    """
    path = Path(run_dir) / PROVENANCE_FILE
    recorded: dict[str, Any] = {}
    if path.is_file():
        try:
            recorded = json.loads(path.read_text())
        except ValueError as error:
            raise RunDirectoryError(f"{path}: not JSON ({error}); delete it to start it again") from None
        if not isinstance(recorded, dict) or not isinstance(recorded.get("sessions", []), list):
            raise RunDirectoryError(f"{path}: expected an object with a list 'sessions'; delete it to start it "
                                    "again")
    this = provenance()
    if iteration == 0:
        recorded.update(this)
    session = {key: this[key] for key in ("commit", "dirty", "host", "cpu")}
    session.update(started=time.strftime("%Y-%m-%dT%H:%M:%S%z"), from_iteration=iteration)
    recorded["sessions"] = list(recorded.get("sessions", [])) + [session]
    write_json(path, recorded)


def _remove_abandoned_stagings(run_dir: Path) -> None:
    """Remove half-built copies of run_dir left by killed creations: their lock is free, and the process that made
    them is gone or is this one (another live one may be between its mkdir and its lock)."""
    for staging in run_dir.parent.glob(f".{run_dir.name}.creating-*"):
        pid = staging.name.rsplit("-", 2)[-2]
        if pid.isdigit() and int(pid) != os.getpid() and _process_alive(int(pid)):
            continue
        try:
            lock = RunLock(staging)
        except RunDirectoryError:
            continue  # being built right now, or already gone
        lock.release()
        shutil.rmtree(staging, ignore_errors=True)


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


# -------------------------------------------------------------------------------------------- progress.csv

def csv_line(values) -> str:
    buffer = io.StringIO()
    csv.writer(buffer).writerow(values)  # "\r\n"-terminated, as progress.csv always was
    return buffer.getvalue()


def progress_line(row: dict[str, Any]) -> str:
    """The progress.csv line of an iteration's row (floats to 6 significant digits)."""
    return csv_line([f"{row[c]:.6g}" if isinstance(row[c], float) else str(row[c]) for c in PROGRESS_COLUMNS])


def write_text(path: Path, text: str) -> None:
    """Write a small text file atomically (a temporary file renamed into place), line ends as given."""
    atomic_write(path, lambda handle: handle.write(text.encode()))


def progress_lines(path: Path) -> list[tuple[int, str]]:
    """(iteration, CSV line) of each row of a run's progress.csv, checked; a last line cut short by a kill
    (no line end) is left out. Raises RunDirectoryError naming the file and the line."""
    try:
        with open(path, newline="") as handle:  # the lines' own ends: rewritten rows keep them
            text = handle.read()
    except FileNotFoundError:
        raise RunDirectoryError(f"{path} is missing (every run directory has it from its creation on). Fix: "
                                f"restore it from a backup, or start the run again") from None
    lines = text.splitlines(keepends=True)
    header = next(csv.reader([lines[0]])) if lines else []
    if tuple(header) != PROGRESS_COLUMNS:
        raise RunDirectoryError(f"{path} line 1: expected the header {','.join(PROGRESS_COLUMNS)}, found "
                                f"{lines[0].strip() if lines else 'an empty file'!r}. Fix: restore the header")
    if len(lines) > 1 and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = next(csv.reader([line]))
        expected = len(rows) + 1
        if len(fields) != len(PROGRESS_COLUMNS) or not fields[0].isdigit() or int(fields[0]) != expected:
            raise RunDirectoryError(
                f"{path} line {number}: expected the row of iteration {expected} ({len(PROGRESS_COLUMNS)} "
                f"comma-separated values, the first {expected}), found {line.strip()!r}. Fix: repair that line "
                f"(rows 1 to the checkpoint's iteration must all be there)")
        for column, value in zip(PROGRESS_COLUMNS[1:], fields[1:]):
            if not _is_number(value):
                raise RunDirectoryError(f"{path} line {number}, column {column}: expected a number, found {value!r}. "
                                        f"{REPAIR_ROW}")
        rows.append((expected, line if line.endswith("\n") else line + "\r\n"))
    return rows


# Deleting a row leaves a gap that a resume refuses (only the checkpoint's own row is kept in it), so the advice for a
# damaged value is to write one back.
REPAIR_ROW = "Fix: write the number back (nan where it is lost)"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_progress(run_dir: Path) -> dict[str, np.ndarray]:
    """progress.csv as columns of floats; a last line still being written by a live run (no line end yet) is
    left out. Raises RunDirectoryError naming the file, and the line of a row that is not numbers."""
    path = Path(run_dir) / "progress.csv"
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise RunDirectoryError(f"{path} is missing (every run directory has it from its creation on); "
                                f"is {Path(run_dir)} a complete ghgg run?") from None
    lines = text.splitlines()
    if not lines:
        raise RunDirectoryError(f"{path} is empty: expected the header {','.join(PROGRESS_COLUMNS)} and a row "
                                f"per iteration")
    columns = next(csv.reader([lines[0]]))
    body = lines[1:-1] if len(lines) > 1 and not text.endswith("\n") else lines[1:]
    values: dict[str, list[float]] = {key: [] for key in columns}
    for number, line in enumerate(body, start=2):
        if not line.strip():
            continue
        fields = next(csv.reader([line]))
        if len(fields) != len(columns):
            raise RunDirectoryError(f"{path} line {number}: expected {len(columns)} comma-separated numbers "
                                    f"({', '.join(columns[:3])}, ...), found {line!r}. Fix: repair that line "
                                    f"(a resume refuses a missing row)")
        for key, field_ in zip(columns, fields):
            try:
                values[key].append(float(field_))
            except ValueError:
                raise RunDirectoryError(f"{path} line {number}, column {key}: expected a number, found "
                                        f"{field_!r}. {REPAIR_ROW}") from None
    return {key: np.array(column) for key, column in values.items()}


# -------------------------------------------------------------------------------- checkpoints and iterations

def saved_iterations(run_dir: Path, sub: str) -> list[int]:
    """The iterations whose SUB/NNNNNN.npz (goals, replay or distance) exist, sorted."""
    return sorted(int(p.stem) for p in (Path(run_dir) / sub).glob("*.npz") if p.stem.isdigit())


def newest_checkpoint(run_dir: Path, which: str = "latest") -> tuple[Path, dict[str, Any]]:
    """The newest complete checkpoint/ ("latest") or best/ ("best") of a run, with its manifest (a run killed
    during a save may hold it as NAME.tmp or NAME.old); its format checked."""
    if which not in ("latest", "best"):
        raise ValueError(f"checkpoint: expected 'latest' or 'best', found {which!r}")
    name = "checkpoint" if which == "latest" else "best"
    found = newest_complete(Path(run_dir) / name)
    if found is None:
        raise CheckpointError(f"{run_dir} has no complete {name}/ yet: expected one after its first iteration")
    directory, manifest = found
    check_format(manifest, directory)
    return directory, manifest


def read_checkpoint(run_dir: Path, which: str = "latest") -> Snapshot:
    """The newest complete checkpoint/ ("latest") or best/ ("best") of a run, read whole (`Snapshot`: directory,
    manifest, the files' bytes) even while the run's trainer saves a new one; its format checked."""
    if which not in ("latest", "best"):
        raise ValueError(f"checkpoint: expected 'latest' or 'best', found {which!r}")
    name = "checkpoint" if which == "latest" else "best"
    snapshot = read_newest_complete(Path(run_dir) / name)
    if snapshot is None:
        raise CheckpointError(f"{run_dir} has no complete {name}/ yet: expected one after its first iteration")
    check_format(snapshot.manifest, snapshot.directory)
    return snapshot


def check_format(manifest: dict[str, Any], where: Path) -> None:
    """Refuse a checkpoint of another CHECKPOINT_FORMAT, saying what to do."""
    found = manifest.get("format")
    if found == CHECKPOINT_FORMAT:
        return
    written = f"ghgg {manifest.get('ghgg_version', '?')}, format {found!r}"
    if isinstance(found, int) and found < CHECKPOINT_FORMAT:
        raise CheckpointError(f"{where}: a checkpoint of an earlier ghgg ({written}); this ghgg ({__version__}) "
                              f"reads format {CHECKPOINT_FORMAT} only. Its progress.csv and config.json stay readable "
                              f"(summaries, curves); to train on, start a new run")
    raise CheckpointError(f"{where}: checkpoint {written}; this ghgg ({__version__}) reads format "
                          f"{CHECKPOINT_FORMAT}: use the ghgg that wrote it")


def inventory(run_dir: Path) -> str:
    """What a run directory holds, for error messages."""
    run_dir = Path(run_dir)
    parts = []
    try:
        lines = (run_dir / "progress.csv").read_text().splitlines()[1:]
    except FileNotFoundError:
        lines = []
    parts.append(f"progress.csv has {len([line for line in lines if line.strip()])} rows")
    for sub in ("goals", "replay"):
        saved = saved_iterations(run_dir, sub)
        parts.append(f"{sub}/ holds iterations {saved[0]}-{saved[-1]}" if saved else f"{sub}/ is empty")
    for name in ("checkpoint", "checkpoint.tmp", "checkpoint.old"):
        path = run_dir / name
        if path.is_dir():
            state = ("without manifest.json" if not (path / "manifest.json").is_file() else
                     f"of iteration {read_json(path / 'manifest.json').get('iteration')}"
                     if complete_manifest(path) is not None else "incomplete or corrupt")
            parts.append(f"{name}/ {state}")
        else:
            parts.append(f"no {name}/")
    return ", ".join(parts)


def recovery_hint(run_dir: Path) -> str:
    return (f"To recover: put a complete checkpoint back into {Path(run_dir) / 'checkpoint'} (e.g. from a "
            f"backup) and resume, or start the run again by deleting {run_dir} (or training into another "
            f"--run-dir)")


def refuse_lost_iterations(run_dir: Path, done: int, rows: list[tuple[int, str]], directory: Path | None) -> None:
    """Refuse when the files show iterations beyond the checkpoint's next one: they would be silently redone.

    A save writes the goals and replay files of iteration k + 1 before its checkpoint, and the progress row
    after it (earlier versions of ghgg wrote the row before it: hence one row past a checkpoint of
    iteration >= 1 is tolerated too).
    """
    latest_file = max(saved_iterations(run_dir, "goals") + saved_iterations(run_dir, "replay"), default=0)
    latest_row = max((iteration for iteration, _ in rows), default=0)
    if latest_file <= done + 1 and latest_row <= (done + 1 if done else 0):
        return
    newest = (f"its newest complete checkpoint ({directory.name}/) is of iteration {done}" if directory
              else "it has no complete checkpoint")
    raise RunDirectoryError(f"{run_dir} cannot be resumed: {inventory(run_dir)}, but {newest}; resuming "
                            f"would silently redo iterations {done + 1}-{max(latest_file, latest_row)}. "
                            f"{recovery_hint(run_dir)}")


def remove_files_outside(run_dir: Path, done: int, first_buffered: int) -> None:
    """Remove what an uninterrupted run would not have: files of iterations after `done`, replay files of
    iterations before `first_buffered` (out of the buffer), and temporary files of interrupted writes."""
    run_dir = Path(run_dir)
    for sub in ("goals", "replay", "distance"):
        for iteration in saved_iterations(run_dir, sub):
            if iteration > done or (sub == "replay" and iteration < first_buffered):
                (run_dir / sub / f"{iteration:06d}.npz").unlink()
        for leftover in (run_dir / sub).glob("*.tmp"):
            leftover.unlink()
    for leftover in run_dir.glob("*.tmp"):
        if leftover.is_file():
            leftover.unlink()


# ------------------------------------------------------------------------------------------------ TensorBoard

def tensorboardx_installed() -> bool:
    import importlib.util

    return importlib.util.find_spec("tensorboardX") is not None


class TensorBoardLog:
    """The progress rows as TensorBoard scalars in RUN_DIR/tensorboard, against env steps (tensorboardX)."""

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = Path(run_dir)
        self._writer = None

    def write(self, row: dict[str, Any]) -> None:
        if self._writer is None:
            from tensorboardX import SummaryWriter  # checked when the run was created or resumed

            self._writer = SummaryWriter(str(self.run_dir / "tensorboard"))
        for key, value in row.items():
            if key not in ("iteration", "env_steps") and np.isfinite(value):
                self._writer.add_scalar(key, value, row["env_steps"])

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
