"""ghgg: Graph-Based Hindsight Goal Generation (G-HGG), HGG and HER on MuJoCo Fetch scenes with obstacles."""

__version__ = "0.1.0"

from ghgg.sim import register_envs as _register_envs; _register_envs()  # noqa: E402,E702  ids ghgg/<Scene>-v0
