"""`FetchGoalEnv`: one Fetch scene as a Gymnasium goal-conditioned env (the GoalEnv contract of Gymnasium-Robotics).

Spaces (float64 observations, float32 actions):

| key / space    | shape | bounds            | content                                                     |
|----------------|-------|-------------------|-------------------------------------------------------------|
| observation    | (25,) | [-10, 10]         | see `ghgg.envs.sim.batch` (positions m, velocities m per step)   |
| achieved_goal  | (3,)  | [-10, 10]         | object position (m)                                         |
| desired_goal   | (3,)  | [-10, 10]         | goal (m)                                                    |
| action         | (4,)  | [-1, 1]           | gripper dx, dy, dz (x 0.05 m), finger command               |

The bounds are finite (Gymnasium's checker warns on infinite ones) and far outside anything reachable: the
table is 1.1 m from the origin and a velocity times 0.04 s stays well below a metre.

``render_mode="rgb_array"`` frames come from Gymnasium's Fetch camera on an OpenGL context that `ghgg.envs.sim.gl`
chooses at the first ``render()``: the backend ``MUJOCO_GL`` names, else on a machine without a display EGL or
OSMesa, whichever works (no ``MUJOCO_GL`` needed before mujoco is imported). Without a render mode no GL is touched.

``reward = compute_reward(achieved_goal, desired_goal, info)`` is 0 within ``scene.distance_threshold`` else -1,
broadcasting over leading axes; ``info["is_success"]`` is a bool. Episodes never terminate; the registered ids
(``ghgg/<SceneName>-v0``) truncate at ``scene.max_episode_steps`` with Gymnasium's TimeLimit.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from ghgg.envs.scenes import Scene
from ghgg.envs.sim import gl
from ghgg.envs.sim.batch import ACTION_DIM, GOAL_DIM, OBS_DIM, FetchBatch
from ghgg.envs.sim.model import GOAL_SITE, id_of

OBS_BOUND = 10.0
RENDER_SIZE = (480, 480)  # height, width of rgb_array frames
CAMERA = {"distance": 2.5, "azimuth": 132.0, "elevation": -14.0, "lookat": (1.3, 0.75, 0.55)}  # Gymnasium's


class FetchGoalEnv(gym.Env):
    """A Fetch scene with a goal: Dict observations {observation, achieved_goal, desired_goal}, Box(-1, 1, (4,)).

    Follows ``gymnasium_robotics.core.GoalEnv`` (compute_reward / compute_terminated / compute_truncated) without
    importing gymnasium_robotics, whose import registers all of its own envs. Inside is a `FetchBatch` of one.

    Seeding follows Gymnasium: ``reset(seed=s)`` reseeds ``self.np_random``; the object start and the goal are
    drawn from it, so ``reset(seed=s)`` then ``reset()`` repeats exactly.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, scene: Scene, render_mode: str | None = None):
        """Args:
          scene: the Scene (``gymnasium.make("ghgg/<name>-v0")`` passes the registered one).
          render_mode: None or "rgb_array".

        Raises:
          ValueError: unknown render_mode.
        """
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or one of {self.metadata['render_modes']}, "
                             f"found {render_mode!r}")
        self.scene = scene
        self.render_mode = render_mode
        self.batch = FetchBatch(scene, 1, nthread=1)
        box = lambda n: spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(n,), dtype=np.float64)  # noqa: E731
        self.observation_space = spaces.Dict(
            {"observation": box(OBS_DIM), "achieved_goal": box(GOAL_DIM), "desired_goal": box(GOAL_DIM)})
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self._renderer: gl.Renderer | None = None

    # ------------------------------------------------------------------------------------------- GoalEnv

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None) -> np.ndarray:
        """Sparse reward over any leading axes: 0 where ||achieved - desired|| < threshold, else -1 (float32)."""
        return self.scene.compute_reward(achieved_goal, desired_goal)

    def compute_terminated(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None) -> bool:
        """Never: the task continues after success."""
        return False

    def compute_truncated(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None) -> bool:
        """Never here: the registered ids truncate with TimeLimit(scene.max_episode_steps)."""
        return False

    # ------------------------------------------------------------------------------------------- Env

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        obs = self.batch.reset(seed=[self.np_random])  # the env's generator draws the object start and goal
        success = self.scene.is_success(obs["achieved_goal"][0], obs["desired_goal"][0])
        return _first(obs), {"is_success": bool(success)}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (ACTION_DIM,):
            raise ValueError(f"action: expected shape ({ACTION_DIM},), found {action.shape}")
        result = self.batch.step(action[None])
        obs = _first(result.observation)
        info = {"is_success": bool(result.success[0])}
        return obs, float(result.reward[0]), False, False, info

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 frame for render_mode "rgb_array", on the OpenGL context `gl.Renderer` chooses.

        Raises:
          RuntimeError (`gl.GLUnavailable`): no OpenGL context can be made here; the message says what to install.
        """
        if self.render_mode is None:
            gym.logger.warn("render() was called without a render_mode; make the env with render_mode='rgb_array'")
            return None
        if self._renderer is None:
            self._renderer = gl.Renderer(self.batch.model, *RENDER_SIZE)
        model = self.batch.model
        model.site_pos[id_of(model, mujoco.mjtObj.mjOBJ_SITE, GOAL_SITE)] = self.batch.goals[0]
        data = self.batch.get_data(0)
        mujoco.mj_forward(model, data)
        camera = mujoco.MjvCamera()
        camera.distance, camera.azimuth, camera.elevation = CAMERA["distance"], CAMERA["azimuth"], CAMERA["elevation"]
        camera.lookat[:] = CAMERA["lookat"]
        self._renderer.update_scene(data, camera=camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.batch.close()


def _first(obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Env 0's entries of a batch observation dict, as new arrays."""
    return {key: value[0].copy() for key, value in obs.items()}
