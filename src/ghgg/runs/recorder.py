"""A training run in its directory: `TrainingRun` drives a `Trainer` and records every iteration with `Recorder`.

After each iteration the recorder saves, in an order that makes every kill recoverable: the iteration's goals
and episodes first (a resume reloads the episodes; LD-HGG's learned distance beside them at some iterations,
rewritten identically when an iteration is redone), the best agent when the test success improved (before the
checkpoint: a resume from the previous checkpoint redoes the iteration and rewrites it identically), the
checkpoint (the agent, the curriculum and the rest of the `LoopState`, with the iteration's progress row), and
the progress row last (the checkpoint holds it too, so a kill between the two loses nothing).

`Recorder.recover` gives the `LoopState` back from the newest complete checkpoint, after checking the directory:
a run whose files show iterations that no complete checkpoint covers is refused, instead of silently starting
again. The run directory's layout and its crash-safe creation are `ghgg.runs.rundir`'s.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ghgg import __version__
from ghgg.core.learned_distance import LearnedDistance
from ghgg.envs import sim
from ghgg.envs.checks import load_scene
from ghgg.envs.scenes import Scene
from ghgg.runs.checkpoint import (
    CheckpointError,
    GhggWarning,
    VersionWarning,
    arrays_to_pytree,
    library_versions,
    newest_complete,
    pytree_to_arrays,
    read_arrays,
    read_json,
    replace_directory,
    settle,
    staging_directory,
    version_differences,
    write_arrays,
    write_json,
    write_manifest,
)
from ghgg.runs.interrupts import interrupts_deferred, raise_if_interrupted
from ghgg.runs.rundir import (
    CHECKPOINT_FORMAT,
    PROGRESS_COLUMNS,
    RunDirectoryError,
    RunLock,
    TensorBoardLog,
    check_format,
    config_hash,
    create_run_dir,
    csv_line,
    inventory,
    load_run_config,
    progress_line,
    progress_lines,
    record_provenance,
    recovery_hint,
    refuse_existing,
    refuse_lost_iterations,
    remove_files_outside,
    set_run_iterations,
    tensorboardx_installed,
    write_text,
)
from ghgg.training.config import TrainConfig, check_with_scene
from ghgg.training.loop import Iteration, LoopState, Trainer, TrainingDiverged

DISTANCE_SNAPSHOT_EVERY = 10
"""Iterations between two of LD-HGG's saved learned distances (distance/NNNNNN.npz; ~70 kB each)."""

# loop.json holds the LoopState's counters and random streams (agent.npz and curriculum.npz hold the rest)
_LOOP_JSON_FIELDS = tuple(name for name in LoopState._fields if name not in ("agent", "curriculum"))


class Recorder:
    """Saves a trainer's iterations into its run directory and recovers the loop state from it."""

    def __init__(self, run_dir: Path, config: TrainConfig, *, tensorboard: bool) -> None:
        self.run_dir = Path(run_dir)
        self.config = config
        self.tensorboard = TensorBoardLog(self.run_dir) if tensorboard else None

    def close(self) -> None:
        if self.tensorboard is not None:
            self.tensorboard.close()

    # ------------------------------------------------------------------------------------------------ saving

    def _distance_snapshot_due(self, trainer: Trainer, iteration: int) -> bool:
        """Whether to keep LD-HGG's learned distance of this iteration (the one its goals were matched with), for
        pictures: the first fitted one, every DISTANCE_SNAPSHOT_EVERY-th and the run's last."""
        metric = trainer.curriculum.metric
        if not (isinstance(metric, LearnedDistance) and metric.fitted):
            return False
        first = not any((self.run_dir / "distance").glob("*.npz"))
        return first or iteration % DISTANCE_SNAPSHOT_EVERY == 0 or iteration == self.config.iterations

    def record(self, trainer: Trainer, iteration: Iteration) -> None:
        """Save one iteration (the order is this module's docstring's)."""
        with interrupts_deferred():  # an interrupt ends the command after the save, never inside it
            row = iteration.row
            tag = f"{row['iteration']:06d}.npz"
            write_arrays(self.run_dir / "goals" / tag, {
                "target_goals": iteration.target_goals, "exploration_goals": iteration.exploration_goals,
                "object_starts": iteration.object_starts, "achieved_final": iteration.episodes.achieved_goal[:, -1],
                "stopped": iteration.goals_stopped})
            write_arrays(self.run_dir / "replay" / tag, iteration.episodes.arrays())
            if self._distance_snapshot_due(trainer, row["iteration"]):
                (self.run_dir / "distance").mkdir(exist_ok=True)
                write_arrays(self.run_dir / "distance" / tag, trainer.curriculum.metric.state_dict())
            if self.tensorboard is not None:
                self.tensorboard.write(row)
            loop = trainer.loop_state()
            if iteration.improved:
                self._save_best(loop)
            line = progress_line(row)
            self._save_checkpoint(loop, line)
            try:
                with open(self.run_dir / "progress.csv", "a", newline="") as handle:
                    handle.write(line)
            except OSError as error:  # a write cut short is restored from the checkpoint on resume
                path = self.run_dir / "progress.csv"
                raise OSError(error.errno, error.strerror or str(error), str(path)) from error
            # Only now is the oldest saved iteration out of the buffer for good (a kill before the checkpoint
            # resumes from the previous one, which still needs it).
            stale = self.run_dir / "replay" / f"{trainer.first_buffered_iteration() - 1:06d}.npz"
            stale.unlink(missing_ok=True)

    def _save_checkpoint(self, loop: LoopState, progress_row: str) -> None:
        final = self.run_dir / "checkpoint"
        staging = staging_directory(final)
        write_arrays(staging / "agent.npz", pytree_to_arrays(loop.agent))
        write_arrays(staging / "curriculum.npz", loop.curriculum)
        write_json(staging / "loop.json", {**{name: getattr(loop, name) for name in _LOOP_JSON_FIELDS},
                                           "progress_row": progress_row})
        write_manifest(staging, ["agent.npz", "curriculum.npz", "loop.json"], self._manifest_meta(loop.iteration))
        replace_directory(final)

    def _save_best(self, loop: LoopState) -> None:
        final = self.run_dir / "best"
        staging = staging_directory(final)
        write_arrays(staging / "agent.npz", pytree_to_arrays(loop.agent))
        write_manifest(staging, ["agent.npz"], self._manifest_meta(loop.iteration))
        replace_directory(final)

    def _manifest_meta(self, iteration: int) -> dict[str, Any]:
        return {"format": CHECKPOINT_FORMAT, "ghgg_version": __version__, "iteration": iteration,
                "config_hash": config_hash(self.config), "versions": library_versions()}

    def _check_meta(self, manifest: dict[str, Any], where: Path) -> None:
        check_format(manifest, where)
        if manifest.get("config_hash") != config_hash(self.config):
            raise CheckpointError(f"{where}: the checkpoint was written with another configuration than "
                                  f"{self.run_dir / 'config.json'}; it cannot be resumed with this one")

    # ------------------------------------------------------------------------------------------------ resume

    def recover(self, trainer: Trainer, iterations: int | None) -> None:
        """Restore `trainer` from the newest complete checkpoint and bring the directory to the state an
        uninterrupted run would have left after it. Every check comes before the first write."""
        try:
            found = newest_complete(self.run_dir / "checkpoint")
        except CheckpointError as error:
            raise CheckpointError(f"{error}. {inventory(self.run_dir)}. {recovery_hint(self.run_dir)}") from None
        try:
            found_best = newest_complete(self.run_dir / "best")
        except CheckpointError as error:
            raise CheckpointError(f"{error}. Fix: delete {self.run_dir / 'best'} and resume (it is written again "
                                  f"when the test success next improves)") from None
        directory, manifest = found if found else (None, {})
        if directory is not None:
            self._check_meta(manifest, directory)
        done = int(manifest.get("iteration", 0))
        if found_best:
            # best/ may be one iteration ahead of the checkpoint (killed between the two saves): the redone
            # iteration saves the same agent again, the run being reproducible (VersionWarning where it may not be).
            self._check_meta(found_best[1], found_best[0])
        rows = progress_lines(self.run_dir / "progress.csv")
        refuse_lost_iterations(self.run_dir, done, rows, directory)
        if iterations is not None and iterations < done:
            raise ValueError(f"--iterations: expected at least the {done} iterations {self.run_dir} has done, "
                             f"found {iterations}")
        last_row = None
        if directory is not None:
            loop, last_row = self._load_checkpoint(directory, manifest, trainer)
            trainer.restore(loop, self._buffered_episodes(trainer.first_buffered_iteration(done), done))
        kept = [line for iteration, line in rows if iteration <= done]
        if len(kept) == done - 1 and last_row is not None:  # killed between the checkpoint and the row
            kept.append(last_row)
        if len(kept) != done:
            raise RunDirectoryError(f"{self.run_dir / 'progress.csv'}: expected rows for iterations 1-{done} (the "
                                    f"checkpoint's), found {len(kept)} of them. {recovery_hint(self.run_dir)}")
        # Every check passed: from here on the directory is brought into shape, in one go.
        with interrupts_deferred():
            record_provenance(self.run_dir, iteration=done)  # first: a damaged provenance.json changes nothing
            settle(self.run_dir / "checkpoint", directory)
            settle(self.run_dir / "best", found_best[0] if found_best else None)
            remove_files_outside(self.run_dir, done, trainer.first_buffered_iteration(done))
            if len(kept) != len(rows) or not (self.run_dir / "progress.csv").read_text().endswith("\n"):
                write_text(self.run_dir / "progress.csv", csv_line(PROGRESS_COLUMNS) + "".join(kept))
            if iterations is not None and iterations != load_run_config(self.run_dir)[0].iterations:
                set_run_iterations(self.run_dir, iterations)

    def _load_checkpoint(self, directory: Path, manifest: dict[str, Any], trainer: Trainer
                         ) -> tuple[LoopState, str | None]:
        """The checkpoint's loop state (the trainer's fresh agent is the template of its arrays) and progress row."""
        changed = version_differences(manifest.get("versions"))
        if changed:
            warnings.warn(f"{directory} was written under other versions ({', '.join(changed)}): the resumed run "
                          f"may no longer be bit-for-bit identical to an uninterrupted one", VersionWarning,
                          stacklevel=5)
        loop = read_json(directory / "loop.json")
        missing = [name for name in _LOOP_JSON_FIELDS if name not in loop] if isinstance(loop, dict) else None
        if missing != []:
            found = f"keys {sorted(loop)}" if isinstance(loop, dict) else f"a JSON {type(loop).__name__}"
            raise CheckpointError(f"{directory / 'loop.json'}: expected an object with {list(_LOOP_JSON_FIELDS)}, "
                                  f"found {found}. {recovery_hint(self.run_dir)}")
        state = LoopState(**{name: loop[name] for name in _LOOP_JSON_FIELDS},
                          agent=arrays_to_pytree(trainer.state, read_arrays(directory / "agent.npz"), "agent"),
                          curriculum=read_arrays(directory / "curriculum.npz"))
        return state, loop.get("progress_row")

    def _buffered_episodes(self, first: int, last: int) -> Iterator[dict[str, Any]]:
        for iteration in range(first, last + 1):
            yield read_arrays(self.run_dir / "replay" / f"{iteration:06d}.npz")


class TrainingRun:
    """A run in its directory: `TrainingRun.create(config, run_dir)` or `TrainingRun.resume(run_dir)`, then `run()`."""

    def __init__(self, trainer: Trainer, run_dir: Path, lock: RunLock, *, tensorboard: bool) -> None:
        self.trainer = trainer
        self.run_dir = Path(run_dir)
        self.recorder = Recorder(run_dir, trainer.config, tensorboard=tensorboard)
        self._lock: RunLock | None = lock

    @property
    def config(self) -> TrainConfig:
        return self.trainer.config

    @property
    def iteration(self) -> int:
        return self.trainer.iteration

    @classmethod
    def create(cls, config: TrainConfig, run_dir: Path, scene: Scene | None = None, *, sim_threads: int = 2
               ) -> TrainingRun:
        """A new run; refuses a run directory that already exists.

        `scene` trains on a Scene object instead of `config.scene` (whose value is then the scene's name);
        either way the full scene definition is saved in config.json, so a resume needs nothing else.
        The directory appears complete or not at all (`ghgg.runs.rundir.create_run_dir`).
        """
        run_dir = Path(run_dir)
        refuse_existing(run_dir)
        if scene is None:
            scene = load_scene(config.scene)
        else:
            config = dataclasses.replace(config, scene=scene.name)
        if config.tensorboard and not tensorboardx_installed():
            raise ValueError("tensorboard=true: expected the package tensorboardX, which is not installed. Fix: "
                             "pip install 'ghgg[tensorboard]', or leave tensorboard=false")
        check_with_scene(config, scene, sim.OBS_DIM, sim.GOAL_DIM, sim.ACTION_DIM)
        trainer = Trainer(config, scene, sim_threads=sim_threads)
        return cls(trainer, run_dir, create_run_dir(run_dir, config, scene), tensorboard=config.tensorboard)

    @classmethod
    def resume(cls, run_dir: Path, iterations: int | None = None, *, sim_threads: int = 2) -> TrainingRun:
        """Continue a run from its newest complete checkpoint (optionally with a new iteration count, which is
        recorded in config.json).

        Nothing is written before every check has passed: a run whose files show more iterations than its
        newest complete checkpoint holds is refused (resuming would silently redo them).
        """
        run_dir = Path(run_dir)
        config, scene = load_run_config(run_dir)
        if iterations is not None:
            config = dataclasses.replace(config, iterations=iterations)
        check_with_scene(config, scene, sim.OBS_DIM, sim.GOAL_DIM, sim.ACTION_DIM)
        trainer = Trainer(config, scene, sim_threads=sim_threads)
        tensorboard = config.tensorboard
        if tensorboard and not tensorboardx_installed():
            tensorboard = False
            warnings.warn(f"tensorboard=true in {run_dir / 'config.json'} but tensorboardX is not installed: this "
                          f"resume writes no TensorBoard events (progress.csv has every value); pip install "
                          f"'ghgg[tensorboard]' to have them", GhggWarning, stacklevel=2)
        run = cls(trainer, run_dir, RunLock(run_dir), tensorboard=tensorboard)
        try:
            run.recorder.recover(trainer, iterations)
        except BaseException:
            run.close()
            raise
        return run

    def close(self) -> None:
        """Release the run directory (its lock, the TensorBoard writer); the end of the process does it too."""
        self.recorder.close()
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def run_iteration(self) -> dict[str, Any]:
        """One iteration of the trainer, recorded; its progress row."""
        try:
            iteration = self.trainer.run_iteration()
        except TrainingDiverged as error:
            done = self.trainer.iteration
            kept = (f"the last checkpoint (iteration {done}) is kept in {self.run_dir / 'checkpoint'}" if done else
                    "no checkpoint had been written yet")
            raise TrainingDiverged(f"{error}; {kept}") from None
        if self._lock is not None:
            self._lock.verify()  # the directory this process locked is still the one it writes into
        try:
            self.recorder.record(self.trainer, iteration)
        except OSError as error:
            raise OSError(error.errno, f"{error.strerror or error}: {error.filename or self.run_dir} (saving iteration "
                                       f"{iteration.row['iteration']}); {self._kept_checkpoint()}") from error
        return iteration.row

    def _kept_checkpoint(self) -> str:
        """What a resume would continue from, after a failed save."""
        try:
            found = newest_complete(self.run_dir / "checkpoint")
        except CheckpointError:
            found = None
        if found is None:
            return f"no complete checkpoint is kept: free some space and start {self.run_dir} again"
        directory, manifest = found
        return (f"the checkpoint of iteration {manifest.get('iteration')} is kept in {directory}: free some space, "
                f"then resume with `ghgg train --resume {self.run_dir}`")

    def run(self, progress: bool = True) -> list[dict[str, Any]]:
        """Run the remaining iterations; returns their progress rows."""
        from tqdm import tqdm

        rows = []
        bar = tqdm(total=self.config.iterations, initial=self.iteration, disable=not progress, unit="it",
                   desc=f"{self.trainer.scene.name} {self.config.method.value} s{self.config.seed}", dynamic_ncols=True)
        try:
            while self.iteration < self.config.iterations:
                raise_if_interrupted()  # a signal whose exception a callback swallowed stops the run here
                row = self.run_iteration()
                rows.append(row)
                bar.set_postfix(test=f"{row['test_success']:.2f}", explore=f"{row['explore_success']:.2f}",
                                it_s=f"{row['wall_s']:.1f}")
                bar.update(1)
        finally:
            bar.close()
            self.recorder.close()
        return rows

