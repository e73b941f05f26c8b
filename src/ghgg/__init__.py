"""ghgg: Graph-Based Hindsight Goal Generation (G-HGG), HGG and HER on MuJoCo Fetch scenes with obstacles.

Importing ghgg registers the built-in scenes with Gymnasium as ``ghgg/<SceneName>-v0`` (cheap: no mujoco import);
``ghgg.register_scene("my_scene.toml")`` registers a scene of one's own and returns its id.
"""

__version__ = "0.1.0"

from ghgg.sim import register_envs as _register_envs  # noqa: E402
from ghgg.sim import register_scene  # noqa: E402, F401  (ghgg.register_scene("my_scene.toml"))

_register_envs()
