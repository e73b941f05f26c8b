"""ghgg: Graph-Based Hindsight Goal Generation (G-HGG), HGG and HER on MuJoCo Fetch scenes with obstacles.

Importing ghgg registers the built-in scenes with Gymnasium as ``ghgg/<SceneName>-v0`` (cheap: no mujoco import);
``ghgg.register_scene("my_scene.toml")`` registers a scene of one's own and returns its id.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__version__ = "0.1.0"

from ghgg.envs.sim import registration as _registration  # noqa: E402


def register_scene(scene: Any) -> str:
    """Register a scene with Gymnasium and return its id ``ghgg/<name>-v0``: a .toml file (loaded and checked by
    `ghgg.envs.checks.load_scene`), a `ghgg.envs.scenes.Scene`, or a built-in scene's name.

    Raises:
        SceneError: the file is invalid (the message names it and the field), the scene takes a built-in scene's
            name, or the id is already registered from another file or a different Scene.
    """
    from ghgg.envs.checks import load_scene  # only when a file is registered: `import ghgg` stays free of scipy

    if isinstance(scene, (str, os.PathLike)) and str(scene) not in _registration.SCENES:
        return _registration.register_scene(load_scene(scene), source=str(Path(scene).resolve()))
    return _registration.register_scene(str(scene) if isinstance(scene, os.PathLike) else scene)


_registration.register_envs()
