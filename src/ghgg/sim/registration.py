"""Gymnasium registration of the built-in scenes as ``ghgg/<SceneName>-v0`` (imports neither mujoco nor the env)."""

from __future__ import annotations

ENTRY_POINT = "ghgg.sim.gym_env:FetchGoalEnv"


def env_id(scene_name: str) -> str:
    """The Gymnasium id of a scene: ``ghgg/<SceneName>-v0``."""
    return f"ghgg/{scene_name}-v0"


def register_envs() -> list[str]:
    """Register every scene of `ghgg.scenes.SCENES` with Gymnasium, once; return the ids.

    Each id makes a `ghgg.sim.FetchGoalEnv` wrapped in TimeLimit(scene.max_episode_steps). Calling it again
    registers nothing new (no override warnings).
    """
    import gymnasium  # noqa: PLC0415  (kept out of module import time)

    from ghgg.scenes import SCENES  # noqa: PLC0415

    ids = []
    for name, scene in SCENES.items():
        gym_id = env_id(name)
        if gym_id not in gymnasium.registry:
            gymnasium.register(id=gym_id, entry_point=ENTRY_POINT, kwargs={"scene_or_name": name},
                               max_episode_steps=scene.max_episode_steps)
        ids.append(gym_id)
    return ids
