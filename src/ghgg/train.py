"""The training loop shared by HER, HGG and G-HGG: rollouts, replay, updates, evaluation, logs, checkpoints.

One iteration (the authors' "cycle"):

1. draw `episodes_per_iteration` target tasks (initial object position, target goal) from the scene;
2. the curriculum turns them into exploration goals (HER: the targets; HGG / G-HGG: the matching);
3. roll the episodes out in batches of `rollout_batch` environments stepped together; after each batch,
   store it, update the normalisers, and run `updates_per_episode` DDPG updates per episode (fused in one
   jitted scan, targets updated every `target_update_every` updates) once `warmup_steps` are collected;
4. evaluate `eval_episodes` deterministic episodes on the target distribution as one batch;
5. log a row of progress.csv and write a checkpoint.

Run directory::

    config.json        resolved configuration, including the full scene definition
    progress.csv       one row per iteration
    goals/NNNNNN.npz   target and exploration goals of each iteration
    replay/NNNNNN.npz  the episodes of each iteration still in the replay buffer (for resuming)
    checkpoint/        agent, curriculum, loop state, manifest (sizes and hashes); best/ the best agent
"""

from __future__ import annotations

import csv
import dataclasses
import fcntl
import hashlib
import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import numpy as np

from ghgg import __version__, agent
from ghgg.agent import AgentConfig
from ghgg.checkpoint import (
    CheckpointError, arrays_to_pytree, pytree_to_arrays, read_arrays, read_json, verify_manifest, write_arrays,
    write_json, write_manifest,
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
            mode: str, random_action_prob: float = 0.0, action_noise_std: float = 0.0) -> Episodes:
    """Run one episode in each of the env's N environments.

    mode: "random" (uniform actions), "explore" (π + noise, or uniform with random_action_prob) or
    "deterministic" (π). object_starts and goals are [N, 3].
    """
    n, horizon = env.num_envs, env.scene.max_episode_steps
    observation = env.reset(object_positions=object_starts, goals=goals)  # the trainer draws its tasks
    obs = np.empty((n, horizon + 1, env.obs_dim), np.float32)
    achieved = np.empty((n, horizon + 1, 3), np.float32)
    actions = np.empty((n, horizon, env.action_dim), np.float32)
    obs[:, 0], achieved[:, 0] = observation["observation"], observation["achieved_goal"]
    for t in range(horizon):
        if mode == "random":
            action = rng.uniform(-1.0, 1.0, size=(n, env.action_dim))
        else:
            action = np.asarray(agent.act(state, observation["observation"], observation["desired_goal"]))
            if mode == "explore":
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
        self._tensorboard = None
        self._lock = None

    def _acquire_lock(self) -> None:
        """Hold RUN_DIR/lock while this trainer lives, so that two processes never write one run."""
        self._lock = open(self.run_dir / "lock", "w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise RunDirectoryError(f"{self.run_dir} is being trained by another process") from None

    # ------------------------------------------------------------------------------------------------ creation

    @classmethod
    def create(cls, config: TrainConfig, run_dir: Path, scene: Scene | None = None, *, sim_threads: int = 2
               ) -> Trainer:
        """A new run; refuses a run directory that already exists.

        `scene` trains on a Scene object instead of `config.scene` (whose value is then the scene's name);
        either way the full scene definition is saved in config.json, so a resume needs nothing else.
        """
        run_dir = Path(run_dir)
        if run_dir.exists():
            raise RunDirectoryError(f"run directory {run_dir} already exists; continue it with "
                                    f"`ghgg train --resume {run_dir}` or choose another --run-dir")
        if scene is None:
            scene = load_scene(config.scene)
        else:
            config = dataclasses.replace(config, scene=scene.name)
        trainer = cls(config, scene, run_dir, sim_threads=sim_threads)
        for sub in ("goals", "replay"):
            (run_dir / sub).mkdir(parents=True)
        trainer._acquire_lock()
        raw = config_to_dict(config)
        write_json(run_dir / "config.json", {"ghgg_version": __version__, "config": raw,
                                             "scene_definition": scene_to_dict(scene)})
        with open(run_dir / "progress.csv", "w", newline="") as handle:
            csv.writer(handle).writerow(PROGRESS_COLUMNS)
        return trainer

    @classmethod
    def resume(cls, run_dir: Path, iterations: int | None = None, *, sim_threads: int = 2) -> Trainer:
        """Continue a run from its last checkpoint (optionally raising its iteration count)."""
        run_dir = Path(run_dir)
        config, scene = load_run_config(run_dir)
        if iterations is not None:
            config = dataclasses.replace(config, iterations=iterations)
        trainer = cls(config, scene, run_dir, sim_threads=sim_threads)
        trainer._acquire_lock()
        if (run_dir / "checkpoint" / "manifest.json").exists() or (run_dir / "checkpoint.old").exists():
            trainer._load_checkpoint()
        trainer._truncate_progress()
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
            episodes = rollout(self.env, self.state, object_starts[chunk], exploration_goals[chunk], self.rng,
                               mode="random" if self.env_steps < config.warmup_steps else "explore",
                               random_action_prob=config.random_action_prob,
                               action_noise_std=config.action_noise_std)
            self.env_steps += config.rollout_batch * scene.max_episode_steps
            timings["sim_s"] += time.perf_counter() - tick
            batches.append(episodes)
            tick = time.perf_counter()
            metrics = self._learn(episodes)
            if metrics:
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

        self.iteration = iteration
        mean = {k: float(np.mean([m[k] for m in losses])) if losses else float("nan")
                for k in ("critic_loss", "actor_loss", "q_mean")}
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

    def evaluate(self, n_episodes: int, rng: np.random.Generator) -> float:
        """Success rate of the deterministic policy over target tasks, at the last step."""
        if n_episodes != self.eval_env.num_envs:
            raise ValueError(f"eval episodes: this trainer evaluates {self.eval_env.num_envs} at a time, "
                             f"found {n_episodes}")
        object_starts = self.scene.sample_object_starts(rng, n_episodes)
        goals = self.scene.goal.sample(rng, n_episodes)
        episodes = rollout(self.eval_env, self.state, object_starts, goals, rng, mode="deterministic")
        return float(episodes.success.mean())

    def _value(self, obs: np.ndarray, goals: np.ndarray) -> np.ndarray:
        return np.asarray(agent.value(self.state, obs, goals))

    # ---------------------------------------------------------------------------------------- logs and state

    def _write_iteration(self, row: dict[str, Any], episodes: Episodes, target_goals: np.ndarray,
                         exploration_goals: np.ndarray, object_starts: np.ndarray) -> None:
        tag = f"{row['iteration']:06d}.npz"
        write_arrays(self.run_dir / "goals" / tag, {
            "target_goals": target_goals, "exploration_goals": exploration_goals, "object_starts": object_starts,
            "achieved_final": episodes.achieved_goal[:, -1], "stopped": np.array(not self.curriculum.active)})
        write_arrays(self.run_dir / "replay" / tag, episodes.arrays())
        with open(self.run_dir / "progress.csv", "a", newline="") as handle:
            csv.writer(handle).writerow([_format(row[c]) for c in PROGRESS_COLUMNS])
        self._log_tensorboard(row)
        self._save_checkpoint(best=row["test_success"] > self.best_success)
        self.best_success = max(self.best_success, row["test_success"])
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
        if not self.config.tensorboard:
            return
        if self._tensorboard is None:
            try:
                from tensorboardX import SummaryWriter
            except ImportError:
                raise RuntimeError("tensorboard=true needs tensorboardX: pip install 'ghgg[tensorboard]'") from None
            self._tensorboard = SummaryWriter(str(self.run_dir / "tensorboard"))
        for key, value in row.items():
            if key not in ("iteration", "env_steps") and np.isfinite(value):
                self._tensorboard.add_scalar(key, value, row["env_steps"])

    def _loop_state(self) -> dict[str, Any]:
        return {"iteration": self.iteration, "env_steps": self.env_steps, "best_success": self.best_success,
                "rng": self.rng.bit_generator.state, "eval_rng": self.eval_rng.bit_generator.state}

    def _save_checkpoint(self, best: bool) -> None:
        final, staging, old = (self.run_dir / name for name in ("checkpoint", "checkpoint.tmp", "checkpoint.old"))
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir()
        write_arrays(staging / "agent.npz", pytree_to_arrays(self.state))
        write_arrays(staging / "curriculum.npz", self.curriculum.state_dict())
        write_json(staging / "loop.json", self._loop_state())
        write_manifest(staging, ["agent.npz", "curriculum.npz", "loop.json"], self._manifest_meta())
        if final.exists():
            final.rename(old)
        staging.rename(final)
        shutil.rmtree(old, ignore_errors=True)
        if best:
            best_dir = self.run_dir / "best"
            best_dir.mkdir(exist_ok=True)
            write_arrays(best_dir / "agent.npz", pytree_to_arrays(self.state))
            write_manifest(best_dir, ["agent.npz"], self._manifest_meta())

    def _manifest_meta(self) -> dict[str, Any]:
        return {"format": CHECKPOINT_FORMAT, "ghgg_version": __version__, "iteration": self.iteration,
                "config_hash": _config_hash(config_to_dict(self.config))}

    def _check_meta(self, manifest: dict[str, Any], where: Path) -> None:
        if manifest.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(f"{where}: checkpoint format {manifest.get('format')!r} (ghgg "
                                  f"{manifest.get('ghgg_version')}), this ghgg {__version__} reads format "
                                  f"{CHECKPOINT_FORMAT}")
        if manifest.get("config_hash") != _config_hash(config_to_dict(self.config)):
            raise CheckpointError(f"{where}: the checkpoint was written with another configuration than "
                                  f"{self.run_dir / 'config.json'}; it cannot be resumed with this one")

    def _load_checkpoint(self) -> None:
        directory = self.run_dir / "checkpoint"
        if not (directory / "manifest.json").exists():  # killed between the two renames of a save
            directory = self.run_dir / "checkpoint.old"
        manifest = verify_manifest(directory)
        self._check_meta(manifest, directory)
        self.state = arrays_to_pytree(self.state, read_arrays(directory / "agent.npz"), "agent")
        self.curriculum.load_state_dict(read_arrays(directory / "curriculum.npz"))
        loop = read_json(directory / "loop.json")
        self.iteration, self.env_steps = int(loop["iteration"]), int(loop["env_steps"])
        self.best_success = float(loop["best_success"])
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

    def _truncate_progress(self) -> None:
        """Drop progress rows written after the checkpoint (a kill between the row and the checkpoint)."""
        path = self.run_dir / "progress.csv"
        with open(path, newline="") as handle:
            rows = list(csv.reader(handle))
        kept = [rows[0]] + [r for r in rows[1:] if r and int(r[0]) <= self.iteration]
        if len(kept) != len(rows):
            with open(path, "w", newline="") as handle:
                csv.writer(handle).writerows(kept)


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
    """progress.csv as columns of floats; a last row still being written by a live run is left out."""
    with open(Path(run_dir) / "progress.csv", newline="") as handle:
        reader = csv.DictReader(handle)
        columns = reader.fieldnames or list(PROGRESS_COLUMNS)
        rows = [r for r in reader if all(r.get(k) not in (None, "") for k in columns)]
    return {key: np.array([float(r[key]) for r in rows]) for key in columns}


def evaluate_run(run_dir: Path, *, episodes: int = 100, which: str = "latest", seed: int = 12345) -> dict[str, Any]:
    """Success of a run's latest or best agent over `episodes` deterministic target tasks."""
    from ghgg.sim import FetchBatch

    run_dir = Path(run_dir)
    config, scene = load_run_config(run_dir)
    directory = run_dir / ("checkpoint" if which == "latest" else "best")
    manifest = verify_manifest(directory)
    if manifest.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{directory}: checkpoint format {manifest.get('format')!r}, this ghgg reads "
                              f"{CHECKPOINT_FORMAT}")
    env = FetchBatch(scene, episodes)
    template = agent.init_agent(jax.random.key(0), env.obs_dim, env.goal_dim, env.action_dim, config.agent)
    state = arrays_to_pytree(template, read_arrays(directory / "agent.npz"), "agent")
    rng = np.random.default_rng(seed)
    result = rollout(env, state, scene.sample_object_starts(rng, episodes), scene.goal.sample(rng, episodes), rng,
                     mode="deterministic")
    iteration = manifest.get("iteration")
    return {"run_dir": str(run_dir), "checkpoint": which, "iteration": iteration, "episodes": episodes,
            "success": float(result.success.mean())}
