"""Gymnasium registration of scenes as ``ghgg/<SceneName>-v0`` (imports neither mujoco nor the env): the id makes the
env with the Scene itself.

`register_envs` registers the built-in scenes (``import ghgg`` calls it); `register_scene` registers a scene of
one's own, e.g. a TOML file, with that scene's episode length.
"""

from __future__ import annotations

from typing import Any

from ghgg.envs.scenes import SCENES, Scene, SceneError

ENTRY_POINT = "ghgg.envs.sim.gym_env:FetchGoalEnv"

# id -> what `register_scene` registered it from (a resolved .toml path, or the Scene itself).
_SOURCES: dict[str, Any] = {}


def env_id(scene_name: str) -> str:
    """The Gymnasium id of a scene: ``ghgg/<SceneName>-v0``."""
    return f"ghgg/{scene_name}-v0"


def register_envs() -> list[str]:
    """Register every scene of `ghgg.envs.scenes.SCENES` with Gymnasium, once; return the ids.

    Each id makes a `ghgg.envs.sim.FetchGoalEnv` wrapped in TimeLimit(scene.max_episode_steps). Calling it again
    registers nothing new (no override warnings).
    """
    import gymnasium  # noqa: PLC0415  (kept out of module import time)

    ids = []
    for name, scene in SCENES.items():
        gym_id = env_id(name)
        if gym_id not in gymnasium.registry:
            gymnasium.register(id=gym_id, entry_point=ENTRY_POINT, kwargs={"scene": scene},
                               max_episode_steps=scene.max_episode_steps)
        ids.append(gym_id)
    return ids


def register_scene(scene: Scene | str, source: str | None = None) -> str:
    """Register a scene of one's own with Gymnasium; return its id ``ghgg/<scene.name>-v0``.

    ``gymnasium.make(register_scene(scene))`` then gives a `ghgg.envs.sim.FetchGoalEnv` of that scene in
    TimeLimit(scene.max_episode_steps) (``gymnasium.make("ghgg/FetchPush-v0", scene=...)`` would keep
    FetchPush's 50 steps); the id makes envs of exactly that scene. ``ghgg.register_scene("my_scene.toml")``
    loads and checks a file first and registers it with its path as the source: after editing the file, register
    it again to pick up the change.

    Args:
        scene: a `ghgg.envs.scenes.Scene`, or a built-in scene's name (its id is returned).
        source: the resolved path of the file the scene was read from, if any: the same file may be registered
            again, and errors name it.

    Raises:
        SceneError: the scene takes a built-in scene's name, or the id is already registered from another file or
            a different Scene.
    """
    import gymnasium  # noqa: PLC0415

    if isinstance(scene, str) and scene in SCENES:
        register_envs()
        return env_id(scene)
    if not isinstance(scene, Scene):
        raise SceneError(f"register_scene: expected a .toml path or a Scene, found {scene!r}")
    source = scene if source is None else source
    gym_id = env_id(scene.name)
    prefix = f"{source}: " if isinstance(source, str) else ""  # errors name the file, as load_scene's do
    if scene.name in SCENES:
        if scene != SCENES[scene.name]:
            raise SceneError(f"{prefix}name: {scene.name!r} is a built-in scene's ({gym_id}); give this scene its "
                             "own name")
        register_envs()
        return gym_id
    if gym_id in gymnasium.registry:
        previous = _SOURCES.get(gym_id)
        if previous != source:  # a file is known by its path, a Scene by its value
            where = previous if isinstance(previous, str) else "elsewhere" if previous is None else "another Scene"
            raise SceneError(f"{prefix}name: {gym_id} is already registered from {where}; give this scene another "
                             "name")
        del gymnasium.registry[gym_id]  # the same source again: take its current contents, without a warning
    gymnasium.register(id=gym_id, entry_point=ENTRY_POINT, kwargs={"scene": scene},
                       max_episode_steps=scene.max_episode_steps)
    _SOURCES[gym_id] = source
    return gym_id
