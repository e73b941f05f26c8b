"""ghgg: Graph-Based Hindsight Goal Generation (G-HGG), HGG and HER on MuJoCo Fetch scenes with obstacles.

Importing ghgg registers the built-in scenes with Gymnasium as ``ghgg/<SceneName>-v0`` (cheap: no mujoco import).
"""

__version__ = "0.1.0"

from ghgg.sim import register_envs as _register_envs  # noqa: E402

_register_envs()
