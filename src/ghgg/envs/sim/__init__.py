"""The batched Fetch simulator: MuJoCo models of scenes, `FetchBatch` (N envs in one object) and `FetchGoalEnv`.

| name             | what                                                                          | module            |
|------------------|-------------------------------------------------------------------------------|-------------------|
| build_model      | `Scene` -> mujoco.MjModel (Fetch robot, tables, obstacles, cube, sensors)     | ghgg.envs.sim.model    |
| FetchBatch       | N envs of one scene stepped together on a thread pool, array observations     | ghgg.envs.sim.batch    |
| StepResult       | what FetchBatch.step returns (observation dict, reward, success)              | ghgg.envs.sim.batch    |
| FetchGoalEnv     | Gymnasium GoalEnv (Dict observation, Box action) wrapping a batch of one      | ghgg.envs.sim.gym_env  |
| register_envs    | register ``ghgg/<SceneName>-v0`` for every built-in scene                     | ghgg.envs.sim.registration |
| register_scene   | register a scene of one's own (a .toml file or a Scene), return its id       | ghgg.envs.sim.registration |

Attributes load lazily, so ``import ghgg.envs.sim`` (and the registration ``import ghgg`` runs) does not import mujoco.
"""

from __future__ import annotations

import importlib
from typing import Any

from ghgg.envs.sim.registration import env_id, register_envs, register_scene

_LAZY = {
    "build_model": "ghgg.envs.sim.model",
    "build_spec": "ghgg.envs.sim.model",
    "sensor_slices": "ghgg.envs.sim.model",
    "GOAL_SITE": "ghgg.envs.sim.model",
    "id_of": "ghgg.envs.sim.model",
    "FetchBatch": "ghgg.envs.sim.batch",
    "OBS_DIM": "ghgg.envs.sim.batch",
    "GOAL_DIM": "ghgg.envs.sim.batch",
    "ACTION_DIM": "ghgg.envs.sim.batch",
    "CAMERA": "ghgg.envs.sim.gym_env",
    "StepResult": "ghgg.envs.sim.batch",
    "euler_from_axes": "ghgg.envs.sim.batch",
    "FetchGoalEnv": "ghgg.envs.sim.gym_env",
}

__all__ = ["env_id", "register_envs", "register_scene", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'ghgg.envs.sim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
