"""Episodes of an agent in a `FetchBatch`: the warm-up's random actions, exploration, and the test policy.

`rollout` runs one episode in each of a batch's environments (`ghgg.runs.loading.evaluate_run` measures a saved
agent's test success with it, as the trainer's evaluation does).
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass

import numpy as np

from ghgg.core import agent

EVAL_SEED = 12345
"""Seed of the tasks of `ghgg eval` and `ghgg video` (training evaluates on its own seeded stream)."""


class RolloutMode(enum.Enum):
    """How `rollout` chooses actions."""

    RANDOM = "random"  # uniform in [-1, 1]: the warm-up
    EXPLORE = "explore"  # clip(pi(s) + N(0, std^2)), replaced by a uniform action with probability p
    DETERMINISTIC = "deterministic"  # pi(s): the test policy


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

    @classmethod
    def concatenate(cls, batches: list[Episodes]) -> Episodes:
        """The batches' episodes, in order, as one batch."""
        return cls(*(np.concatenate([getattr(b, f.name) for b in batches]) for f in dataclasses.fields(cls)))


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
