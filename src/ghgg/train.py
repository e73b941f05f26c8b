"""The training loop shared by HER, HGG and G-HGG, as the paper's algorithm box.

One iteration (the authors' "cycle", `Trainer.run_iteration`):

1. **tasks**: draw `episodes_per_iteration` target tasks (initial object position, target goal) from the scene;
2. **choose goals**: the curriculum turns them into exploration goals (HER: the targets; HGG / G-HGG: the
   matching);
3. in batches of `rollout_batch` environments stepped together: **collect** the batch's episodes, **store**
   them (and update the normalisers), **update**: `updates_per_episode` DDPG updates per episode (fused in
   one jitted scan, targets updated every `target_update_every` updates) once `warmup_steps` are collected;
4. the iteration's trajectories enter the curriculum's pool;
5. **evaluate** `eval_episodes` deterministic episodes on the target distribution as one batch;
6. **log**: the iteration's goals and episodes, the best agent when it improved, the checkpoint, then the
   progress row (the checkpoint holds the row too, so a kill between the two loses nothing).

The run directory's layout and its crash-safe creation are `ghgg.rundir`'s; `Trainer.resume` continues from
the newest complete checkpoint and refuses a directory whose files show iterations that no complete checkpoint
covers, instead of silently starting again. A divergence guard stops a run (before saving the iteration) on
non-finite losses or agent state, or when Q stays far outside its clip range for several iterations.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import jax
import numpy as np

from ghgg import __version__, agent
from ghgg.agent import AgentConfig
from ghgg.checkpoint import (
    CheckpointError, GhggWarning, VersionWarning, arrays_to_pytree, library_versions, newest_complete, pytree_to_arrays,
    read_arrays, read_json, replace_directory, settle, staging_directory, version_differences, write_arrays,
    write_json, write_manifest,
)
from ghgg.config import TrainConfig
from ghgg.curriculum import GoalCurriculum
from ghgg.replay import EpisodeReplay
from ghgg.rollout import Episodes, RolloutMode, rollout
from ghgg.rundir import (  # noqa: F401  (read_progress: results/ scripts import it from here)
    CHECKPOINT_FORMAT, PROGRESS_COLUMNS, RunDirectoryError, RunLock, TensorBoardLog, check_format, config_hash,
    create_run_dir, csv_line, inventory, load_run_config, progress_line, progress_lines, read_progress,
    recovery_hint, refuse_existing, refuse_lost_iterations, remove_files_outside, set_run_iterations,
    tensorboardx_installed, write_text,
)
from ghgg.scene_check import load_scene
from ghgg.scenes import Scene


class TrainingDiverged(RuntimeError):
    """The losses, parameters or Q values left any sensible range; the run was stopped before saving them."""


# The divergence guard. A healthy critic's Q stays near its clip range [-1/(1-gamma), 0]; the guard fires when
# the iteration's mean Q lies more than Q_FAR_FACTOR range widths outside it for DIVERGENCE_PATIENCE iterations
# in a row (one stray iteration is not enough), or at once on a non-finite loss or parameter.
Q_FAR_FACTOR = 10.0
DIVERGENCE_PATIENCE = 3


class PhaseTimes(dict):
    """Seconds spent in each phase of an iteration: ``with times("sim_s"): ...`` adds the block's duration."""

    @contextlib.contextmanager
    def __call__(self, phase: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self[phase] = self.get(phase, 0.0) + time.perf_counter() - start


class Trainer:
    """A run in its directory: `Trainer.create(config, run_dir)` or `Trainer.resume(run_dir)`, then `run()`."""

    def __init__(self, config: TrainConfig, scene: Scene, run_dir: Path, *, sim_threads: int = 2) -> None:
        """sim_threads: MuJoCo threads of the rollouts; results do not depend on it (bit for bit)."""
        from ghgg.sim import FetchBatch  # the simulator is heavy to import; the CLI imports train for --help

        self.config = config
        self.scene = scene
        self.run_dir = Path(run_dir)
        self.method = config.method
        self.env = FetchBatch(scene, config.rollout_batch, nthread=sim_threads)
        self.eval_env = FetchBatch(scene, config.eval_episodes, nthread=sim_threads)
        train_seed, eval_seed, agent_seed = np.random.SeedSequence(config.seed).spawn(3)
        self.rng = np.random.default_rng(train_seed)
        self.eval_rng = np.random.default_rng(eval_seed)
        self.state = agent.init_agent(jax.random.key(int(agent_seed.generate_state(1)[0])), self.env.obs_dim,
                                      self.env.goal_dim, self.env.action_dim, config.agent)
        self.replay = EpisodeReplay(config.replay, scene.max_episode_steps, self.env.obs_dim, self.env.goal_dim,
                                    self.env.action_dim, scene.compute_reward)
        self.curriculum = GoalCurriculum(scene, self.method, config.curriculum, obs_dim=self.env.obs_dim,
                                         gamma=config.agent.gamma)
        self.iteration = 0
        self.env_steps = 0
        self.best_success = -1.0
        self.q_out_of_range = 0  # iterations in a row whose mean Q was far outside its clip range
        self.tensorboard = config.tensorboard  # False on a resume where tensorboardX is missing
        self._last_row: str | None = None  # the progress line of the checkpoint's iteration, if it holds one
        self._tensorboard = TensorBoardLog(self.run_dir)
        self._lock: RunLock | None = None

    def close(self) -> None:
        """Release the run directory (its lock, the TensorBoard writer); the end of the process does it too."""
        self._tensorboard.close()
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    # ------------------------------------------------------------------------------------------------ creation

    @classmethod
    def create(cls, config: TrainConfig, run_dir: Path, scene: Scene | None = None, *, sim_threads: int = 2
               ) -> Trainer:
        """A new run; refuses a run directory that already exists.

        `scene` trains on a Scene object instead of `config.scene` (whose value is then the scene's name);
        either way the full scene definition is saved in config.json, so a resume needs nothing else.
        The directory appears complete or not at all (`ghgg.rundir.create_run_dir`).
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
        trainer = cls(config, scene, run_dir, sim_threads=sim_threads)
        trainer._lock = create_run_dir(run_dir, config, scene)
        return trainer

    @classmethod
    def resume(cls, run_dir: Path, iterations: int | None = None, *, sim_threads: int = 2) -> Trainer:
        """Continue a run from its newest complete checkpoint (optionally with a new iteration count, which is
        recorded in config.json).

        Nothing is written before every check has passed: a run whose files show more iterations than its
        newest complete checkpoint holds is refused (resuming would silently redo them).
        """
        run_dir = Path(run_dir)
        config, scene = load_run_config(run_dir)
        if iterations is not None:
            config = dataclasses.replace(config, iterations=iterations)
        trainer = cls(config, scene, run_dir, sim_threads=sim_threads)
        if config.tensorboard and not tensorboardx_installed():
            trainer.tensorboard = False
            warnings.warn(f"tensorboard=true in {run_dir / 'config.json'} but tensorboardX is not installed: this "
                          f"resume writes no TensorBoard events (progress.csv has every value); pip install "
                          f"'ghgg[tensorboard]' to have them", GhggWarning, stacklevel=2)
        trainer._lock = RunLock(run_dir)
        try:
            trainer._recover(iterations)
        except BaseException:
            trainer.close()
            raise
        return trainer

    # ------------------------------------------------------------------------------------------------ the loop

    def run(self, progress: bool = True) -> list[dict[str, Any]]:
        """Run the remaining iterations; returns their progress rows."""
        from tqdm import tqdm

        rows = []
        bar = tqdm(total=self.config.iterations, initial=self.iteration, disable=not progress, unit="it",
                   desc=f"{self.scene.name} {self.method.value} s{self.config.seed}", dynamic_ncols=True)
        try:
            while self.iteration < self.config.iterations:
                row = self.run_iteration()
                rows.append(row)
                bar.set_postfix(test=f"{row['test_success']:.2f}", explore=f"{row['explore_success']:.2f}",
                                it_s=f"{row['wall_s']:.1f}")
                bar.update(1)
        finally:
            bar.close()
            self._tensorboard.close()
        return rows

    def run_iteration(self) -> dict[str, Any]:
        """One iteration: tasks, choose goals, then per batch collect, store and update; evaluate, log."""
        config = self.config
        start = time.perf_counter()
        times = PhaseTimes.fromkeys(("sim_s", "update_s", "eval_s", "curriculum_s"), 0.0)
        iteration = self.iteration + 1

        object_starts = self.scene.sample_object_starts(self.rng, config.episodes_per_iteration)
        target_goals = self.scene.goal.sample(self.rng, config.episodes_per_iteration)
        was_active = self.curriculum.active
        with times("curriculum_s"):
            exploration_goals = self.curriculum.exploration_goals(
                iteration, object_starts, target_goals, self._value, self.rng)

        losses: list[dict[str, float]] = []
        batches: list[Episodes] = []
        for first in range(0, config.episodes_per_iteration, config.rollout_batch):
            chunk = slice(first, first + config.rollout_batch)
            with times("sim_s"):
                batches.append(self._collect(object_starts[chunk], exploration_goals[chunk]))
            with times("update_s"):
                self._store(batches[-1])
                metrics = self._update(len(batches[-1].success))
                if metrics:
                    self._check_finite(iteration, metrics)
                    losses.append(metrics)
        episodes = Episodes.concatenate(batches)
        with times("curriculum_s"):
            self.curriculum.add_trajectories(episodes.achieved_goal, episodes.obs[:, 0])

        with times("eval_s"):
            test_success = self.evaluate(config.eval_episodes, self.eval_rng)

        mean = {k: float(np.mean([m[k] for m in losses])) if losses else float("nan")
                for k in ("critic_loss", "actor_loss", "q_mean")}
        self._check_q_range(iteration, mean)
        self.iteration = iteration
        row = {"iteration": iteration, "episodes": iteration * config.episodes_per_iteration,
               "env_steps": self.env_steps, "test_success": test_success,
               "explore_success": float(episodes.success.mean()), **mean,
               "close_fraction": self.curriculum.last_close_fraction if was_active else float("nan"),
               "goals_stopped": self.curriculum.stopped_at or 0,
               "wall_s": time.perf_counter() - start, **times}
        self._write_iteration(row, episodes, target_goals, exploration_goals, object_starts)
        return row

    def _collect(self, object_starts: np.ndarray, goals: np.ndarray) -> Episodes:
        """A batch of episodes towards the exploration goals: random actions during the warm-up, then π + noise."""
        config = self.config
        mode = RolloutMode.RANDOM if self.env_steps < config.warmup_steps else RolloutMode.EXPLORE
        episodes = rollout(self.env, self.state, object_starts, goals, self.rng, mode=mode,
                           random_action_prob=config.random_action_prob, action_noise_std=config.action_noise_std)
        self.env_steps += len(goals) * self.scene.max_episode_steps
        return episodes

    def _store(self, episodes: Episodes) -> None:
        """Store a batch of episodes and update the normalisers with a relabelled sample of the buffer."""
        self.replay.store(episodes.obs, episodes.achieved_goal, episodes.desired_goal, episodes.action)
        sample = self.replay.sample_for_normalizer(
            self.rng, len(episodes.success) * self.config.normalizer_samples_per_episode)
        self.state = agent.update_normalizers(self.state, sample["obs"], sample["goal"])

    def _update(self, n_episodes: int) -> dict[str, float] | None:
        """The DDPG updates that `n_episodes` new episodes earn (none during the warm-up); their mean losses."""
        config = self.config
        if self.env_steps < config.warmup_steps or config.updates_per_episode == 0:
            return None
        batches = self.replay.sample(self.rng, n_episodes * config.updates_per_episode, config.agent.batch_size,
                                     return_steps=config.agent.return_steps, return_lambda=config.agent.return_lambda)
        self.state, metrics = agent.update_many(self.state, batches, target_update_every=config.target_update_every)
        return {k: float(v) for k, v in metrics.items()}

    def evaluate(self, n_episodes: int, rng: np.random.Generator) -> float:
        """Success rate of the deterministic policy over target tasks, at the last step."""
        if n_episodes != self.eval_env.num_envs:
            raise ValueError(f"eval episodes: this trainer evaluates {self.eval_env.num_envs} at a time, "
                             f"found {n_episodes}")
        object_starts = self.scene.sample_object_starts(rng, n_episodes)
        goals = self.scene.goal.sample(rng, n_episodes)
        episodes = rollout(self.eval_env, self.state, object_starts, goals, rng, mode=RolloutMode.DETERMINISTIC)
        return float(episodes.success.mean())

    def _value(self, obs: np.ndarray, goals: np.ndarray) -> np.ndarray:
        return np.asarray(agent.value(self.state, obs, goals))

    # ------------------------------------------------------------------------------------ divergence guard

    def _check_finite(self, iteration: int, metrics: dict[str, float]) -> None:
        """Stop at once on a non-finite loss or parameter: the next rollout would act on NaNs."""
        bad = [f"{k}={v}" for k, v in metrics.items() if not np.isfinite(v)]
        leaves = jax.tree_util.tree_leaves(self.state)
        if not all(np.isfinite(leaf).all() for leaf in map(np.asarray, leaves)
                   if np.issubdtype(leaf.dtype, np.floating)):
            paths = [jax.tree_util.keystr(path) for path, leaf in jax.tree_util.tree_flatten_with_path(self.state)[0]
                     if np.issubdtype(np.asarray(leaf).dtype, np.floating) and not np.isfinite(leaf).all()]
            bad.append(f"non-finite agent state ({', '.join(paths[:3])}{', ...' if len(paths) > 3 else ''})")
        if bad:
            raise self._diverged(iteration, ", ".join(bad))

    def _check_q_range(self, iteration: int, mean: dict[str, float]) -> None:
        """Count the iterations in a row whose mean Q lies far outside [-1/(1-gamma), 0]; stop at the limit."""
        q_min = self.config.agent.q_min
        far = Q_FAR_FACTOR * -q_min
        q = mean["q_mean"]
        if np.isnan(q) or q_min - far <= q <= far:  # NaN: no updates in this iteration (warm-up)
            self.q_out_of_range = 0
            return
        self.q_out_of_range += 1
        if self.q_out_of_range >= DIVERGENCE_PATIENCE:
            raise self._diverged(iteration, f"the critic's mean Q was outside [{q_min - far:g}, {far:g}] "
                                 f"({Q_FAR_FACTOR:g} widths beyond its clip range [{q_min:g}, 0]) for "
                                 f"{self.q_out_of_range} iterations in a row, now q_mean={q:.3g}, "
                                 f"critic_loss={mean['critic_loss']:.3g}")

    def _diverged(self, iteration: int, what: str) -> TrainingDiverged:
        lr = self.config.agent
        kept = (f"the last checkpoint (iteration {self.iteration}) is kept in {self.run_dir / 'checkpoint'}"
                if self.iteration else "no checkpoint had been written yet")
        return TrainingDiverged(
            f"training diverged in iteration {iteration}: {what}. Likely cause: learning rates too large "
            f"(agent.actor_lr={lr.actor_lr:g}, agent.critic_lr={lr.critic_lr:g}; the defaults are "
            f"{AgentConfig.actor_lr:g}). Stopped without saving this iteration; {kept}. Fix: start a new run with "
            f"smaller agent.actor_lr and agent.critic_lr (a resume would repeat the same iterations)")

    # ------------------------------------------------------------------------------------- saving (the log)

    def _write_iteration(self, row: dict[str, Any], episodes: Episodes, target_goals: np.ndarray,
                         exploration_goals: np.ndarray, object_starts: np.ndarray) -> None:
        """Save the iteration. The order makes every kill recoverable: the episodes first (the checkpoint's
        resume reloads them), the best agent before the checkpoint (a resume from the previous checkpoint
        redoes the iteration and rewrites it identically), the progress row last (the checkpoint holds it)."""
        tag = f"{row['iteration']:06d}.npz"
        write_arrays(self.run_dir / "goals" / tag, {
            "target_goals": target_goals, "exploration_goals": exploration_goals, "object_starts": object_starts,
            "achieved_final": episodes.achieved_goal[:, -1], "stopped": np.array(not self.curriculum.active)})
        write_arrays(self.run_dir / "replay" / tag, episodes.arrays())
        if self.tensorboard:
            self._tensorboard.write(row)
        if row["test_success"] > self.best_success:
            self.best_success = row["test_success"]  # before the checkpoint records it
            self._save_best()
        line = progress_line(row)
        self._save_checkpoint(line)
        with open(self.run_dir / "progress.csv", "a", newline="") as handle:
            handle.write(line)
        # Only now is the oldest saved iteration out of the buffer for good (a kill before the checkpoint
        # resumes from the previous one, which still needs it).
        stale = self.run_dir / "replay" / f"{self._first_buffered_iteration() - 1:06d}.npz"
        stale.unlink(missing_ok=True)

    def _first_buffered_iteration(self) -> int:
        """The oldest iteration with episodes still in the replay buffer after `self.iteration`."""
        per_iteration = self.config.episodes_per_iteration
        iterations_held = -(-self.config.replay.capacity_episodes // per_iteration)  # ceil
        return max(1, self.iteration - iterations_held + 1)

    def _loop_state(self, progress_line: str) -> dict[str, Any]:
        return {"iteration": self.iteration, "env_steps": self.env_steps, "best_success": self.best_success,
                "q_out_of_range": self.q_out_of_range, "progress_row": progress_line,
                "rng": self.rng.bit_generator.state, "eval_rng": self.eval_rng.bit_generator.state}

    def _save_checkpoint(self, progress_line: str) -> None:
        final = self.run_dir / "checkpoint"
        staging = staging_directory(final)
        write_arrays(staging / "agent.npz", pytree_to_arrays(self.state))
        write_arrays(staging / "curriculum.npz", self.curriculum.state_dict())
        write_json(staging / "loop.json", self._loop_state(progress_line))
        write_manifest(staging, ["agent.npz", "curriculum.npz", "loop.json"], self._manifest_meta())
        replace_directory(final)

    def _save_best(self) -> None:
        final = self.run_dir / "best"
        staging = staging_directory(final)
        write_arrays(staging / "agent.npz", pytree_to_arrays(self.state))
        write_manifest(staging, ["agent.npz"], self._manifest_meta())
        replace_directory(final)

    def _manifest_meta(self) -> dict[str, Any]:
        return {"format": CHECKPOINT_FORMAT, "ghgg_version": __version__, "iteration": self.iteration,
                "config_hash": config_hash(self.config), "versions": library_versions()}

    def _check_meta(self, manifest: dict[str, Any], where: Path) -> None:
        check_format(manifest, where)
        if manifest.get("config_hash") != config_hash(self.config):
            raise CheckpointError(f"{where}: the checkpoint was written with another configuration than "
                                  f"{self.run_dir / 'config.json'}; it cannot be resumed with this one")

    # ------------------------------------------------------------------------------------------------ resume

    def _recover(self, iterations: int | None) -> None:
        """Load the newest complete checkpoint and bring the directory to the state an uninterrupted run
        would have left after it. Every check comes before the first write."""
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
        if directory is not None:
            self._load_checkpoint(directory, manifest)
        kept = [line for iteration, line in rows if iteration <= done]
        if len(kept) == done - 1 and self._last_row is not None:  # killed between the checkpoint and the row
            kept.append(self._last_row)
        if len(kept) != done:
            raise RunDirectoryError(f"{self.run_dir / 'progress.csv'}: expected rows for iterations 1-{done} (the "
                                    f"checkpoint's), found {len(kept)} of them. {recovery_hint(self.run_dir)}")
        # Every check passed: from here on the directory is brought into shape.
        settle(self.run_dir / "checkpoint", directory)
        settle(self.run_dir / "best", found_best[0] if found_best else None)
        remove_files_outside(self.run_dir, done, self._first_buffered_iteration())
        if len(kept) != len(rows) or not (self.run_dir / "progress.csv").read_text().endswith("\n"):
            write_text(self.run_dir / "progress.csv", csv_line(PROGRESS_COLUMNS) + "".join(kept))
        if iterations is not None and iterations != load_run_config(self.run_dir)[0].iterations:
            set_run_iterations(self.run_dir, iterations)

    def _load_checkpoint(self, directory: Path, manifest: dict[str, Any]) -> None:
        changed = version_differences(manifest.get("versions"))
        if changed:
            warnings.warn(f"{directory} was written under other versions ({', '.join(changed)}): the resumed run "
                          f"may no longer be bit-for-bit identical to an uninterrupted one", VersionWarning,
                          stacklevel=4)
        self.state = arrays_to_pytree(self.state, read_arrays(directory / "agent.npz"), "agent")
        self.curriculum.load_state_dict(read_arrays(directory / "curriculum.npz"))
        loop = read_json(directory / "loop.json")
        self.iteration, self.env_steps = int(loop["iteration"]), int(loop["env_steps"])
        self.best_success = float(loop["best_success"])
        self.q_out_of_range = int(loop.get("q_out_of_range", 0))  # absent before ghgg wrote it
        self._last_row = loop.get("progress_row")
        self.rng.bit_generator.state = loop["rng"]
        self.eval_rng.bit_generator.state = loop["eval_rng"]
        self._reload_replay()

    def _reload_replay(self) -> None:
        """Store again the episodes of the iterations still in the buffer, in their original slots and order."""
        per_iteration = self.config.episodes_per_iteration
        first = self._first_buffered_iteration()
        self.replay.seek((first - 1) * per_iteration)
        for iteration in range(first, self.iteration + 1):
            data = read_arrays(self.run_dir / "replay" / f"{iteration:06d}.npz")
            for start in range(0, per_iteration, self.config.rollout_batch):
                chunk = slice(start, start + self.config.rollout_batch)
                self.replay.store(data["obs"][chunk], data["achieved_goal"][chunk], data["desired_goal"][chunk],
                                  data["action"][chunk])
