"""The training loop shared by HER, HGG and G-HGG, as the paper's algorithm box, and nothing else.

One iteration (the authors' "cycle", `Trainer.run_iteration`):

1. **tasks**: draw `episodes_per_iteration` target tasks (initial object position, target goal) from the scene;
2. **choose goals**: the curriculum turns them into exploration goals (HER: the targets; HGG / G-HGG: the
   matching);
3. in batches of `rollout_batch` environments stepped together: **collect** the batch's episodes, **store**
   them (and update the normalisers), **update**: `updates_per_episode` DDPG updates per episode (fused in
   one jitted scan, targets updated every `target_update_every` updates) once `warmup_steps` are collected;
4. the iteration's trajectories enter the curriculum's pool;
5. **evaluate** `eval_episodes` deterministic episodes on the target distribution as one batch.

The Trainer touches no file. Everything it carries from one iteration to the next is one `LoopState` value
(`loop_state` / `restore`), apart from the replay buffer's episodes, which `restore` takes back as they were
stored; `ghgg.runs.recorder` saves both after every iteration and gives them back on a resume. A divergence guard
stops a run (before the iteration is returned, so the last checkpoint kept is the last good one) on non-finite
losses or agent state, or when the iteration's mean Q leaves the return range the reward allows.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterable, Iterator
from typing import Any, NamedTuple

import jax
import numpy as np

from ghgg.core import agent
from ghgg.core.agent import AgentConfig, AgentState
from ghgg.core.curriculum import GoalCurriculum
from ghgg.core.replay import EpisodeReplay
from ghgg.envs import sim  # mujoco loads with the first FetchBatch (`ghgg video` must choose its GL first)
from ghgg.envs.scenes import Scene
from ghgg.training.config import TrainConfig
from ghgg.training.rollout import Episodes, RolloutMode, rollout


class LoopState(NamedTuple):
    """What the loop carries from one iteration to the next (the replay buffer's episodes aside)."""

    iteration: int  # iterations done
    env_steps: int  # env steps collected
    best_success: float  # highest test success so far (-1 before the first test)
    rng: dict[str, Any]  # the training stream's bit_generator.state
    eval_rng: dict[str, Any]  # the test tasks' stream's bit_generator.state
    agent: AgentState
    curriculum: dict[str, np.ndarray]  # GoalCurriculum.state_dict()


class Iteration(NamedTuple):
    """What one iteration made: its progress row and what it explored with."""

    row: dict[str, Any]  # iteration, episodes, env_steps, test_success, ..., timings (ghgg.runs.rundir.PROGRESS_COLUMNS)
    episodes: Episodes  # the exploration episodes, in the order they were collected
    target_goals: np.ndarray  # [K, 3]
    exploration_goals: np.ndarray  # [K, 3]
    object_starts: np.ndarray  # [K, 3]
    goals_stopped: bool  # whether the curriculum had stopped generating goals by the end of the iteration
    improved: bool  # whether the test success beat every earlier one


class TrainingDiverged(RuntimeError):
    """The losses, parameters or Q values left any sensible range; the run was stopped before saving them."""


# The divergence guard. The sparse reward's returns lie in [-1/(1-gamma), 0] and the critic regresses onto targets
# clipped into that range, so its mean Q on the batch's actions leaves it only by the regression's noise: the guard
# fires on the first iteration whose mean Q lies more than Q_MARGIN range widths outside it, or on a non-finite loss
# or parameter. The margin: every committed run's q_mean (results/**/progress.csv, gamma 0.98, width 50) lie in
# [-10.6, -0.46] and the tests' tiny runs reach +0.02 at their first update, while learning rates of 3, 10 and 30
# gave +13.6, +45 and +134 (critic loss 18,046 at 30); 0.1 widths is 5 for gamma 0.98, above 0 and below -50.
Q_MARGIN = 0.1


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
    """The loop of one run: `run_iteration()` until `config.iterations`; no file I/O (`ghgg.runs` records it)."""

    def __init__(self, config: TrainConfig, scene: Scene, *, sim_threads: int = 2) -> None:
        """sim_threads: MuJoCo threads of the rollouts; results do not depend on it (bit for bit)."""
        self.config = config
        self.scene = scene
        self.method = config.method
        self.env = sim.FetchBatch(scene, config.rollout_batch, nthread=sim_threads)
        self.eval_env = sim.FetchBatch(scene, config.eval_episodes, nthread=sim_threads)
        train_seed, eval_seed, agent_seed = np.random.SeedSequence(config.seed).spawn(3)
        self.rng = np.random.default_rng(train_seed)
        self.eval_rng = np.random.default_rng(eval_seed)
        self.state = agent.init_agent(jax.random.key(int(agent_seed.generate_state(1)[0])), self.env.obs_dim,
                                      self.env.goal_dim, self.env.action_dim, config.agent)
        self.replay = EpisodeReplay(config.replay, scene.max_episode_steps, self.env.obs_dim, self.env.goal_dim,
                                    self.env.action_dim, scene.compute_reward)
        self.curriculum = GoalCurriculum(scene, self.method, config.curriculum, obs_dim=self.env.obs_dim,
                                         gamma=config.agent.gamma, seed=config.seed)
        self.iteration = 0
        self.env_steps = 0
        self.best_success = -1.0

    # ------------------------------------------------------------------------------------------------ the loop

    def run_iteration(self) -> Iteration:
        """One iteration: tasks, choose goals, then per batch collect, store and update; evaluate."""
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
        improved = test_success > self.best_success
        self.best_success = max(self.best_success, test_success)
        row = {"iteration": iteration, "episodes": iteration * config.episodes_per_iteration,
               "env_steps": self.env_steps, "test_success": test_success,
               "explore_success": float(episodes.success.mean()), **mean,
               "close_fraction": self.curriculum.last_close_fraction if was_active else float("nan"),
               "goals_stopped": self.curriculum.stopped_at or 0,
               "wall_s": time.perf_counter() - start, **times}
        return Iteration(row, episodes, target_goals, exploration_goals, object_starts,
                         goals_stopped=not self.curriculum.active, improved=improved)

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
        self.state, metrics = agent.update_many(self.state, batches, target_update_every=config.target_update_every,
                                                 target_smoothing=config.agent.target_smoothing)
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

    def q_bounds(self) -> tuple[float, float]:
        """The mean Q the guard accepts: the return range [-1/(1-gamma), 0] widened by Q_MARGIN widths each side."""
        q_min = self.config.agent.q_min
        margin = Q_MARGIN * -q_min
        return q_min - margin, margin

    def _check_q_range(self, iteration: int, mean: dict[str, float]) -> None:
        """Stop when the iteration's mean Q lies outside `q_bounds` (NaN: no updates yet, in the warm-up)."""
        low, high = self.q_bounds()
        q = mean["q_mean"]
        if np.isnan(q) or low <= q <= high:
            return
        raise self._diverged(iteration, f"the critic's mean Q was {q:.3g}, outside [{low:g}, {high:g}] (the return "
                             f"range [{self.config.agent.q_min:g}, 0] of the -1/0 reward, widened by {Q_MARGIN:g} of "
                             f"its width each side), critic_loss={mean['critic_loss']:.3g}")

    def _diverged(self, iteration: int, what: str) -> TrainingDiverged:
        lr = self.config.agent
        return TrainingDiverged(
            f"training diverged in iteration {iteration}: {what}. Likely cause: learning rates too large "
            f"(agent.actor_lr={lr.actor_lr:g}, agent.critic_lr={lr.critic_lr:g}; the defaults are "
            f"{AgentConfig.actor_lr:g}). Stopped without saving this iteration. Fix: start a new run with smaller "
            f"agent.actor_lr and agent.critic_lr (a resume would repeat the same iterations)")

    # ------------------------------------------------------------------------------------------ the loop state

    def loop_state(self) -> LoopState:
        """The loop's state after the last iteration (arrays are the live ones: save them before going on)."""
        return LoopState(self.iteration, self.env_steps, self.best_success,
                         self.rng.bit_generator.state, self.eval_rng.bit_generator.state, self.state,
                         self.curriculum.state_dict())

    def first_buffered_iteration(self, iteration: int | None = None) -> int:
        """The oldest iteration whose episodes the replay buffer still holds after `iteration` (default: the last)."""
        iteration = self.iteration if iteration is None else iteration
        iterations_held = -(-self.config.replay.capacity_episodes // self.config.episodes_per_iteration)  # ceil
        return max(1, iteration - iterations_held + 1)

    def restore(self, loop: LoopState, buffered_episodes: Iterable[dict[str, np.ndarray]]) -> None:
        """Continue from `loop`; `buffered_episodes` are the episode arrays (`Episodes.arrays()`) of iterations
        `first_buffered_iteration(loop.iteration)` .. `loop.iteration`, in order, stored again in their slots."""
        self.iteration, self.env_steps = int(loop.iteration), int(loop.env_steps)
        self.best_success = float(loop.best_success)
        self.rng.bit_generator.state = loop.rng
        self.eval_rng.bit_generator.state = loop.eval_rng
        self.state = loop.agent
        self.curriculum.load_state_dict(loop.curriculum)
        per_iteration = self.config.episodes_per_iteration
        self.replay.seek((self.first_buffered_iteration() - 1) * per_iteration)
        for data in buffered_episodes:
            for start in range(0, per_iteration, self.config.rollout_batch):
                chunk = slice(start, start + self.config.rollout_batch)
                self.replay.store(data["obs"][chunk], data["achieved_goal"][chunk], data["desired_goal"][chunk],
                                  data["action"][chunk])
