"""The training loop shared by HER, HGG and G-HGG: rollouts, replay, updates, evaluation, logs, checkpoints.

One iteration (the authors' "cycle"):

1. draw `episodes_per_iteration` target tasks (initial object position, target goal) from the scene;
2. the curriculum turns them into exploration goals (HER: the targets; HGG / G-HGG: the matching);
3. roll the episodes out in batches of `rollout_batch` environments stepped together; after each batch,
   store it, update the normalisers, and run `updates_per_episode` DDPG updates per episode (fused in one
   jitted scan, targets updated every `target_update_every` updates) once `warmup_steps` are collected;
4. evaluate `eval_episodes` deterministic episodes on the target distribution as one batch;
5. write the iteration's goals and episodes, the best agent when it improved, the checkpoint, then the
   progress row (the checkpoint holds the row too, so a kill between the two loses nothing).

Run directory::

    config.json        resolved configuration, including the full scene definition
    progress.csv       one row per iteration
    goals/NNNNNN.npz   target and exploration goals of each iteration
    replay/NNNNNN.npz  the episodes of each iteration still in the replay buffer (for resuming)
    checkpoint/        agent, curriculum, loop state, manifest (sizes, hashes, library versions)
    best/              the agent of the best test success so far (same manifest)

Crash safety: a new run directory is built under a hidden temporary name and renamed into place, so it
either exists complete or not at all. Checkpoint directories are replaced by renames (`ghgg.checkpoint`);
`Trainer.resume` continues from the newest complete checkpoint and refuses a directory whose files show
iterations that no complete checkpoint covers, instead of silently starting again. A divergence guard stops
a run (before saving the iteration) on non-finite losses or agent state, or when Q stays far outside its clip
range for several iterations.
"""

from __future__ import annotations

import csv
import dataclasses
import enum
import fcntl
import hashlib
import importlib.util
import io
import json
import os
import shutil
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import numpy as np

from ghgg import __version__, agent
from ghgg.agent import AgentConfig
from ghgg.checkpoint import (
    CheckpointError, GhggWarning, VersionWarning, arrays_to_pytree, library_versions, newest_complete, pytree_to_arrays,
    read_arrays, read_json, replace_directory, settle, staging_directory, verify_manifest, version_differences,
    write_arrays, write_json, write_manifest,
)
from ghgg.config import config_from_dict, config_to_dict
from ghgg.curriculum import CurriculumConfig, GoalCurriculum, Method
from ghgg.replay import EpisodeReplay, ReplayConfig
from ghgg.scenes import Scene, load_scene, scene_from_dict, scene_to_dict

CHECKPOINT_FORMAT = 2  # 2: AgentHParams.clip_sum


@dataclass(frozen=True)
class TrainConfig:
    """A training run; every value has the authors' default."""

    scene: str = "FetchPushLabyrinth"  # built-in scene name or path of a .toml scene
    method: str = "ghgg"  # "her", "hgg" or "ghgg"
    iterations: int = 400  # iterations to run (each: episodes_per_iteration episodes)
    seed: int = 0  # seeds every random stream of the run
    episodes_per_iteration: int = 50  # K = M: target tasks and episodes per iteration
    rollout_batch: int = 50  # episodes simulated together; 1 reproduces the authors' schedule
    updates_per_episode: int = 20  # DDPG updates per episode rolled out
    target_update_every: int = 20  # updates between polyak target updates
    warmup_steps: int = 10_000  # env steps of uniform random actions before the first update
    random_action_prob: float = 0.3  # probability of a uniform random exploration action
    action_noise_std: float = 0.2  # std of the Gaussian noise added to π(s) when exploring
    normalizer_samples_per_episode: int = 256  # relabelled transitions per episode for the normaliser
    eval_episodes: int = 100  # deterministic test episodes after every iteration
    tensorboard: bool = False  # also write TensorBoard events (needs tensorboardX)
    agent: AgentConfig = field(default_factory=AgentConfig)
    replay: ReplayConfig = field(default_factory=ReplayConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)

    def __post_init__(self) -> None:
        Method.parse(self.method)
        positive = ("iterations", "episodes_per_iteration", "rollout_batch", "target_update_every",
                    "normalizer_samples_per_episode", "eval_episodes")
        for name in positive:
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}: expected an integer >= 1, found {value!r}")
        for name in ("updates_per_episode", "warmup_steps"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: expected an integer >= 0, found {getattr(self, name)!r}")
        if self.episodes_per_iteration % self.rollout_batch:
            raise ValueError(f"rollout_batch: must divide episodes_per_iteration={self.episodes_per_iteration}, "
                             f"found {self.rollout_batch}")
        if not 0.0 <= self.random_action_prob <= 1.0:
            raise ValueError(f"random_action_prob: expected a value in [0, 1], found {self.random_action_prob}")
        if self.action_noise_std < 0:
            raise ValueError(f"action_noise_std: expected >= 0, found {self.action_noise_std}")

    @property
    def method_enum(self) -> Method:
        return Method.parse(self.method)


PROGRESS_COLUMNS = (
    "iteration", "episodes", "env_steps", "test_success", "explore_success", "critic_loss", "actor_loss",
    "q_mean", "close_fraction", "goals_stopped", "wall_s", "sim_s", "update_s", "eval_s", "curriculum_s",
)
TIMING_COLUMNS = ("wall_s", "sim_s", "update_s", "eval_s", "curriculum_s")


class RunDirectoryError(RuntimeError):
    """The run directory cannot be used as asked (it exists, or it is not a run)."""


class TrainingDiverged(RuntimeError):
    """The losses, parameters or Q values left any sensible range; the run was stopped before saving them."""


# The divergence guard. A healthy critic's Q stays near its clip range [-1/(1-gamma), 0]; the guard fires when
# the iteration's mean Q lies more than Q_FAR_FACTOR range widths outside it for DIVERGENCE_PATIENCE iterations
# in a row (one stray iteration is not enough), or at once on a non-finite loss or parameter.
Q_FAR_FACTOR = 10.0
DIVERGENCE_PATIENCE = 3


class RolloutMode(enum.Enum):
    """How `rollout` chooses actions."""

    RANDOM = "random"  # uniform in [-1, 1]: the warm-up
    EXPLORE = "explore"  # clip(pi(s) + N(0, std^2)), replaced by a uniform action with probability p
    DETERMINISTIC = "deterministic"  # pi(s): the test policy


def _config_hash(raw: dict[str, Any]) -> str:
    """Identity of a run's configuration; `iterations` may grow on resume, so it is left out."""
    raw = {k: v for k, v in raw.items() if k != "iterations"}
    return hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()


@dataclass
class Episodes:
    """A batch of E finished episodes of T steps."""

    obs: np.ndarray  # [E, T+1, obs_dim]
    achieved_goal: np.ndarray  # [E, T+1, 3]
    desired_goal: np.ndarray  # [E, T, 3]
    action: np.ndarray  # [E, T, action_dim]
    success: np.ndarray  # [E] success at the last step

    def arrays(self) -> dict[str, np.ndarray]:
        return dataclasses.asdict(self)


def rollout(env, state, object_starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator, *,
            mode: RolloutMode | str, random_action_prob: float = 0.0, action_noise_std: float = 0.0) -> Episodes:
    """Run one episode in each of the env's N environments.

    mode: a RolloutMode (or its value): RANDOM (uniform actions), EXPLORE (π + N(0, action_noise_std²), or with
    probability random_action_prob per env and step a uniform action) or DETERMINISTIC (π; `rng` is not used).
    object_starts and goals are [N, 3].
    """
    try:
        mode = RolloutMode(mode)
    except ValueError:
        raise ValueError(f"rollout mode: expected one of {[m.value for m in RolloutMode]}, found {mode!r}") from None
    n, horizon = env.num_envs, env.scene.max_episode_steps
    observation = env.reset(object_positions=object_starts, goals=goals)  # the trainer draws its tasks
    obs = np.empty((n, horizon + 1, env.obs_dim), np.float32)
    achieved = np.empty((n, horizon + 1, 3), np.float32)
    actions = np.empty((n, horizon, env.action_dim), np.float32)
    obs[:, 0], achieved[:, 0] = observation["observation"], observation["achieved_goal"]
    for t in range(horizon):
        if mode is RolloutMode.RANDOM:
            action = rng.uniform(-1.0, 1.0, size=(n, env.action_dim))
        else:
            action = np.asarray(agent.act(state, observation["observation"], observation["desired_goal"]))
            if mode is RolloutMode.EXPLORE:
                action = np.clip(action + rng.normal(0.0, action_noise_std, size=action.shape), -1.0, 1.0)
                uniform = rng.uniform(-1.0, 1.0, size=action.shape)
                action = np.where(rng.uniform(size=(n, 1)) < random_action_prob, uniform, action)
        result = env.step(action)
        observation = result.observation
        obs[:, t + 1], achieved[:, t + 1] = observation["observation"], observation["achieved_goal"]
        actions[:, t] = action
    desired = np.repeat(np.asarray(goals, np.float32)[:, None], horizon, axis=1)
    return Episodes(obs, achieved, desired, actions, np.asarray(result.success, bool))


class Trainer:
    """A run in its directory: `Trainer.create(config, run_dir)` or `Trainer.resume(run_dir)`, then `run()`."""

    def __init__(self, config: TrainConfig, scene: Scene, run_dir: Path, *, sim_threads: int = 2) -> None:
        """sim_threads: MuJoCo threads of the rollouts; results do not depend on it (bit for bit)."""
        from ghgg.sim import FetchBatch  # the simulator is heavy to import; the CLI imports train for --help

        self.config = config
        self.scene = scene
        self.run_dir = Path(run_dir)
        self.method = config.method_enum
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
        self._tensorboard = None
        self._lock = None

    def _acquire_lock(self) -> None:
        """Hold RUN_DIR/lock while this trainer lives, so that two processes never write one run."""
        self._lock = open(self.run_dir / "lock", "w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            self._lock = None
            raise RunDirectoryError(f"{self.run_dir} is being trained by another process") from None

    def close(self) -> None:
        """Release the run directory (its lock, the TensorBoard writer); the end of the process does it too."""
        if self._tensorboard is not None:
            self._tensorboard.close()
            self._tensorboard = None
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    # ------------------------------------------------------------------------------------------------ creation

    @classmethod
    def create(cls, config: TrainConfig, run_dir: Path, scene: Scene | None = None, *, sim_threads: int = 2
               ) -> Trainer:
        """A new run; refuses a run directory that already exists.

        `scene` trains on a Scene object instead of `config.scene` (whose value is then the scene's name);
        either way the full scene definition is saved in config.json, so a resume needs nothing else.
        The directory is built under a hidden temporary name beside it and renamed into place: it appears
        complete or not at all, and of two processes creating it at once one gets the "already exists" error.
        """
        run_dir = Path(run_dir)
        _refuse_existing(run_dir)
        if scene is None:
            scene = load_scene(config.scene)
        else:
            config = dataclasses.replace(config, scene=scene.name)
        if config.tensorboard and not _tensorboardx_installed():
            raise ValueError("tensorboard=true: expected the package tensorboardX, which is not installed. Fix: "
                             "pip install 'ghgg[tensorboard]', or leave tensorboard=false")
        trainer = cls(config, scene, run_dir, sim_threads=sim_threads)
        run_dir.parent.mkdir(parents=True, exist_ok=True)
        _remove_abandoned_stagings(run_dir)
        staging = run_dir.with_name(f".{run_dir.name}.creating-{os.getpid()}-{os.urandom(4).hex()}")
        try:
            staging.mkdir()
            trainer.run_dir = staging
            trainer._acquire_lock()  # first, so that a creation in progress is never taken for an abandoned one
            for sub in ("goals", "replay"):
                (staging / sub).mkdir()
            write_json(staging / "config.json", {"ghgg_version": __version__, "config": config_to_dict(config),
                                                 "scene_definition": scene_to_dict(scene)})
            _write_text(staging / "progress.csv", _csv_line(PROGRESS_COLUMNS))
            try:
                os.rename(staging, run_dir)
            except OSError:  # another process created run_dir after the check above
                raise RunDirectoryError(f"run directory {run_dir} already exists (created by another process "
                                        f"just now); choose another --run-dir") from None
        except BaseException as error:
            trainer.close()  # as the end of a killed process would
            if isinstance(error, Exception):  # an error, not a kill: nothing to leave behind
                shutil.rmtree(staging, ignore_errors=True)
            raise
        trainer.run_dir = run_dir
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
        if config.tensorboard and not _tensorboardx_installed():
            trainer.tensorboard = False
            warnings.warn(f"tensorboard=true in {run_dir / 'config.json'} but tensorboardX is not installed: this "
                          f"resume writes no TensorBoard events (progress.csv has every value); pip install "
                          f"'ghgg[tensorboard]' to have them", GhggWarning, stacklevel=2)
        trainer._acquire_lock()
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
            if self._tensorboard is not None:
                self._tensorboard.close()
                self._tensorboard = None
        return rows

    def run_iteration(self) -> dict[str, Any]:
        config, scene = self.config, self.scene
        start = time.perf_counter()
        timings = dict.fromkeys(("sim_s", "update_s", "eval_s", "curriculum_s"), 0.0)
        iteration = self.iteration + 1

        object_starts = scene.sample_object_starts(self.rng, config.episodes_per_iteration)
        target_goals = scene.goal.sample(self.rng, config.episodes_per_iteration)
        tick = time.perf_counter()
        was_active = self.curriculum.active
        exploration_goals = self.curriculum.exploration_goals(
            iteration, object_starts, target_goals, self._value, self.rng)
        timings["curriculum_s"] += time.perf_counter() - tick

        losses: list[dict[str, float]] = []
        batches: list[Episodes] = []
        for first in range(0, config.episodes_per_iteration, config.rollout_batch):
            chunk = slice(first, first + config.rollout_batch)
            tick = time.perf_counter()
            mode = RolloutMode.RANDOM if self.env_steps < config.warmup_steps else RolloutMode.EXPLORE
            episodes = rollout(self.env, self.state, object_starts[chunk], exploration_goals[chunk], self.rng,
                               mode=mode, random_action_prob=config.random_action_prob,
                               action_noise_std=config.action_noise_std)
            self.env_steps += config.rollout_batch * scene.max_episode_steps
            timings["sim_s"] += time.perf_counter() - tick
            batches.append(episodes)
            tick = time.perf_counter()
            metrics = self._learn(episodes)
            if metrics:
                self._check_finite(iteration, metrics)
                losses.append(metrics)
            timings["update_s"] += time.perf_counter() - tick

        iteration_episodes = Episodes(*(np.concatenate([getattr(b, f.name) for b in batches])
                                        for f in dataclasses.fields(Episodes)))
        tick = time.perf_counter()
        self.curriculum.add_trajectories(iteration_episodes.achieved_goal, iteration_episodes.obs[:, 0])
        timings["curriculum_s"] += time.perf_counter() - tick

        tick = time.perf_counter()
        test_success = self.evaluate(config.eval_episodes, self.eval_rng)
        timings["eval_s"] += time.perf_counter() - tick

        mean = {k: float(np.mean([m[k] for m in losses])) if losses else float("nan")
                for k in ("critic_loss", "actor_loss", "q_mean")}
        self._check_q_range(iteration, mean)
        self.iteration = iteration
        row = {"iteration": iteration, "episodes": iteration * config.episodes_per_iteration,
               "env_steps": self.env_steps, "test_success": test_success,
               "explore_success": float(iteration_episodes.success.mean()), **mean,
               "close_fraction": self.curriculum.last_close_fraction if was_active else float("nan"),
               "goals_stopped": self.curriculum.stopped_at or 0,
               "wall_s": time.perf_counter() - start, **timings}
        self._write_iteration(row, iteration_episodes, target_goals, exploration_goals, object_starts)
        return row

    def _learn(self, episodes: Episodes) -> dict[str, float] | None:
        """Store a batch of episodes, update the normalisers, and run the updates it earns."""
        config = self.config
        self.replay.store(episodes.obs, episodes.achieved_goal, episodes.desired_goal, episodes.action)
        n_episodes = len(episodes.success)
        sample = self.replay.sample_for_normalizer(self.rng, n_episodes * config.normalizer_samples_per_episode)
        self.state = agent.update_normalizers(self.state, sample["obs"], sample["goal"])
        if self.env_steps < config.warmup_steps or config.updates_per_episode == 0:
            return None
        n_updates = n_episodes * config.updates_per_episode
        batches = self.replay.sample(self.rng, n_updates, config.agent.batch_size)
        self.state, metrics = agent.update_many(self.state, batches, target_update_every=config.target_update_every)
        return {k: float(v) for k, v in metrics.items()}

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

    # ------------------------------------------------------------------------------------------- evaluation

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

    # ---------------------------------------------------------------------------------------- logs and state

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
        self._log_tensorboard(row)
        if row["test_success"] > self.best_success:
            self.best_success = row["test_success"]  # before the checkpoint records it
            self._save_best()
        line = _csv_line([_format(row[c]) for c in PROGRESS_COLUMNS])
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

    def _log_tensorboard(self, row: dict[str, Any]) -> None:
        if not self.tensorboard:
            return
        if self._tensorboard is None:
            from tensorboardX import SummaryWriter  # checked when the run was created or resumed

            self._tensorboard = SummaryWriter(str(self.run_dir / "tensorboard"))
        for key, value in row.items():
            if key not in ("iteration", "env_steps") and np.isfinite(value):
                self._tensorboard.add_scalar(key, value, row["env_steps"])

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
                "config_hash": _config_hash(config_to_dict(self.config)), "versions": library_versions()}

    def _check_meta(self, manifest: dict[str, Any], where: Path) -> None:
        if manifest.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(f"{where}: checkpoint format {manifest.get('format')!r} (ghgg "
                                  f"{manifest.get('ghgg_version')}), this ghgg {__version__} reads format "
                                  f"{CHECKPOINT_FORMAT}")
        if manifest.get("config_hash") != _config_hash(config_to_dict(self.config)):
            raise CheckpointError(f"{where}: the checkpoint was written with another configuration than "
                                  f"{self.run_dir / 'config.json'}; it cannot be resumed with this one")

    # ------------------------------------------------------------------------------------------------ resume

    def _recover(self, iterations: int | None) -> None:
        """Load the newest complete checkpoint and bring the directory to the state an uninterrupted run
        would have left after it. Every check comes before the first write."""
        try:
            found = newest_complete(self.run_dir / "checkpoint")
        except CheckpointError as error:
            raise CheckpointError(f"{error}. {self._inventory()}. {self._recovery_hint()}") from None
        try:
            found_best = newest_complete(self.run_dir / "best")
        except CheckpointError as error:
            raise CheckpointError(f"{error}. Fix: delete {self.run_dir / 'best'} and resume (it is written again "
                                  f"when the test success next improves)") from None
        directory, manifest = found if found else (None, {})
        if directory is not None:
            self._check_meta(manifest, directory)
        done = int(manifest.get("iteration", 0))
        rows = _progress_lines(self.run_dir / "progress.csv")
        self._refuse_lost_iterations(done, rows, directory)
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
                                    f"checkpoint's), found {len(kept)} of them. {self._recovery_hint()}")
        # Every check passed: from here on the directory is brought into shape.
        settle(self.run_dir / "checkpoint", directory)
        settle(self.run_dir / "best", found_best[0] if found_best else None)
        self._remove_files_outside(done)
        if len(kept) != len(rows) or not (self.run_dir / "progress.csv").read_text().endswith("\n"):
            _write_text(self.run_dir / "progress.csv", _csv_line(PROGRESS_COLUMNS) + "".join(kept))
        if iterations is not None and iterations != load_run_config(self.run_dir)[0].iterations:
            raw = read_json(self.run_dir / "config.json")
            raw["config"]["iterations"] = iterations
            write_json(self.run_dir / "config.json", raw)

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

    def _saved_iterations(self, sub: str) -> list[int]:
        return sorted(int(p.stem) for p in (self.run_dir / sub).glob("*.npz") if p.stem.isdigit())

    def _refuse_lost_iterations(self, done: int, rows: list[tuple[int, str]], directory: Path | None) -> None:
        """Refuse when the files show iterations beyond the checkpoint's next one: they would be silently redone.

        A save writes the goals and replay files of iteration k + 1 before its checkpoint, and the progress row
        after it (earlier versions of ghgg wrote the row before it: hence one row past a checkpoint of
        iteration >= 1 is tolerated too).
        """
        latest_file = max(self._saved_iterations("goals") + self._saved_iterations("replay"), default=0)
        latest_row = max((iteration for iteration, _ in rows), default=0)
        if latest_file <= done + 1 and latest_row <= (done + 1 if done else 0):
            return
        newest = (f"its newest complete checkpoint ({directory.name}/) is of iteration {done}" if directory
                  else "it has no complete checkpoint")
        raise RunDirectoryError(f"{self.run_dir} cannot be resumed: {self._inventory()}, but {newest}; resuming "
                                f"would silently redo iterations {done + 1}-{max(latest_file, latest_row)}. "
                                f"{self._recovery_hint()}")

    def _inventory(self) -> str:
        """What the run directory holds, for error messages."""
        parts = []
        rows = [line for line in _read_lines(self.run_dir / "progress.csv")[1:] if line.strip()]
        parts.append(f"progress.csv has {len(rows)} rows")
        for sub in ("goals", "replay"):
            saved = self._saved_iterations(sub)
            parts.append(f"{sub}/ holds iterations {saved[0]}-{saved[-1]}" if saved else f"{sub}/ is empty")
        for name in ("checkpoint", "checkpoint.tmp", "checkpoint.old"):
            path = self.run_dir / name
            if path.is_dir():
                state = ("without manifest.json" if not (path / "manifest.json").is_file() else
                         f"of iteration {read_json(path / 'manifest.json').get('iteration')}"
                         if _is_complete(path) else "incomplete or corrupt")
                parts.append(f"{name}/ {state}")
            else:
                parts.append(f"no {name}/")
        return ", ".join(parts)

    def _recovery_hint(self) -> str:
        return (f"To recover: put a complete checkpoint back into {self.run_dir / 'checkpoint'} (e.g. from a "
                f"backup) and resume, or start the run again by deleting {self.run_dir} (or training into another "
                f"--run-dir)")

    def _remove_files_outside(self, done: int) -> None:
        """Remove what an uninterrupted run would not have: files of iterations after the checkpoint, replay
        files already out of the buffer, and temporary files of interrupted writes."""
        first = self._first_buffered_iteration()
        for sub in ("goals", "replay"):
            for iteration in self._saved_iterations(sub):
                if iteration > done or (sub == "replay" and iteration < first):
                    (self.run_dir / sub / f"{iteration:06d}.npz").unlink()
            for leftover in (self.run_dir / sub).glob("*.tmp"):
                leftover.unlink()
        for leftover in self.run_dir.glob("*.tmp"):
            if leftover.is_file():
                leftover.unlink()


def _is_complete(directory: Path) -> bool:
    try:
        verify_manifest(directory)
        return True
    except CheckpointError:
        return False


def _tensorboardx_installed() -> bool:
    return importlib.util.find_spec("tensorboardX") is not None


def _refuse_existing(run_dir: Path) -> None:
    if run_dir.exists() or run_dir.is_symlink():
        hint = (f"continue it with `ghgg train --resume {run_dir}` or choose another --run-dir"
                if (run_dir / "config.json").is_file() else
                "it is not a ghgg run (no config.json): choose another --run-dir, or delete it if it is yours")
        raise RunDirectoryError(f"run directory {run_dir} already exists; {hint}")


def _remove_abandoned_stagings(run_dir: Path) -> None:
    """Remove half-built copies of run_dir left by killed `create`s (their lock is free, or was never taken)."""
    for staging in run_dir.parent.glob(f".{run_dir.name}.creating-*"):
        lock_path = staging / "lock"
        if not lock_path.exists():
            pid = staging.name.rsplit("-", 2)[-2]
            if pid.isdigit() and not _process_alive(int(pid)):
                shutil.rmtree(staging, ignore_errors=True)
            continue
        with open(lock_path, "a") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                continue  # being built right now
        shutil.rmtree(staging, ignore_errors=True)


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def _csv_line(values) -> str:
    buffer = io.StringIO()
    csv.writer(buffer).writerow(values)  # "\r\n"-terminated, as progress.csv always was
    return buffer.getvalue()


def _write_text(path: Path, text: str) -> None:
    """Write a small text file atomically (a temporary file renamed into place)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def _read_lines(path: Path) -> list[str]:
    try:
        return Path(path).read_text().splitlines()
    except FileNotFoundError:
        return []


def _progress_lines(path: Path) -> list[tuple[int, str]]:
    """(iteration, CSV line) of each row of a run's progress.csv, checked; a last line cut short by a kill
    (no line end) is left out. Raises RunDirectoryError naming the file and the line."""
    try:
        text = Path(path).read_text()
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
                f"comma-separated values, the first {expected}), found {line.strip()!r}. Fix: repair or delete "
                f"that line")
        rows.append((expected, line if line.endswith("\n") else line + "\r\n"))
    return rows


def _format(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def load_run_config(run_dir: Path) -> tuple[TrainConfig, Scene]:
    """The config and scene a run directory was created with."""
    run_dir = Path(run_dir)
    if not (run_dir / "config.json").is_file():
        raise RunDirectoryError(f"{run_dir} is not a ghgg run directory (no config.json)")
    raw = read_json(run_dir / "config.json")
    try:
        config = config_from_dict(TrainConfig, raw["config"])
        scene = scene_from_dict(raw["scene_definition"])
    except (KeyError, ValueError) as error:
        raise CheckpointError(f"{run_dir / 'config.json'} does not describe a run of this ghgg version "
                              f"({__version__}): {error}") from error
    return config, scene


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
                                    f"({', '.join(columns[:3])}, ...), found {line!r}. Fix: repair or delete "
                                    f"that line")
        for key, field_ in zip(columns, fields):
            try:
                values[key].append(float(field_))
            except ValueError:
                raise RunDirectoryError(f"{path} line {number}, column {key}: expected a number, found "
                                        f"{field_!r}. Fix: repair or delete that line") from None
    return {key: np.array(column) for key, column in values.items()}


def evaluate_run(run_dir: Path, *, episodes: int = 100, which: str = "latest", seed: int = 12345) -> dict[str, Any]:
    """Success of a run's latest or best agent over `episodes` deterministic target tasks."""
    from ghgg.sim import FetchBatch

    if which not in ("latest", "best"):
        raise ValueError(f"checkpoint: expected 'latest' or 'best', found {which!r}")
    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"--episodes: expected an integer >= 1, found {episodes!r}")
    run_dir = Path(run_dir)
    config, scene = load_run_config(run_dir)
    name = "checkpoint" if which == "latest" else "best"
    found = newest_complete(run_dir / name)  # a run killed during a save may hold it as checkpoint.tmp
    if found is None:
        raise CheckpointError(f"{run_dir} has no complete {name}/ yet: expected one after its first iteration")
    directory, manifest = found
    if manifest.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{directory}: checkpoint format {manifest.get('format')!r}, this ghgg reads "
                              f"{CHECKPOINT_FORMAT}")
    env = FetchBatch(scene, episodes)
    template = agent.init_agent(jax.random.key(0), env.obs_dim, env.goal_dim, env.action_dim, config.agent)
    state = arrays_to_pytree(template, read_arrays(directory / "agent.npz"), "agent")
    rng = np.random.default_rng(seed)
    result = rollout(env, state, scene.sample_object_starts(rng, episodes), scene.goal.sample(rng, episodes), rng,
                     mode=RolloutMode.DETERMINISTIC)
    iteration = manifest.get("iteration")
    return {"run_dir": str(run_dir), "checkpoint": which, "iteration": iteration, "episodes": episodes,
            "success": float(result.success.mean())}
