"""ghgg.envs.sim.FetchGoalEnv and the ghgg/<SceneName>-v0 registrations: the Gymnasium and GoalEnv contracts."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ghgg  # registers the ids
from ghgg.envs.scenes import SCENES
from ghgg.envs.sim import FetchGoalEnv, env_id, register_envs


@pytest.mark.parametrize("name", sorted(SCENES))
def test_check_env_passes_without_warnings(name):
    env = gym.make(env_id(name))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any Gymnasium checker warning fails the test
        check_env(env.unwrapped, skip_render_check=True)  # rendering: see test_rgb_array_rendering
    env.close()


def test_check_env_on_the_registered_wrapper_and_time_limit():
    assert set(register_envs()) == {env_id(name) for name in SCENES}  # idempotent, no override warnings
    env = gym.make("ghgg/FetchPushLabyrinth-v0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    unexpected = [str(w.message) for w in caught if "different from the unwrapped" not in str(w.message)]
    assert not unexpected, unexpected
    assert env.spec.max_episode_steps == SCENES["FetchPushLabyrinth"].max_episode_steps == 100
    obs, info = env.reset(seed=0)
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"} and obs["observation"].shape == (25,)
    for t in range(100):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert not terminated and truncated == (t == 99)
        assert isinstance(info["is_success"], bool)
        assert reward == env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        assert info["is_success"] == (reward == 0.0)
    env.close()


def test_compute_reward_is_vectorised():
    env = FetchGoalEnv(SCENES["FetchPush"])
    rng = np.random.default_rng(0)
    achieved = rng.uniform(1.2, 1.5, size=(6, 5, 3))
    desired = achieved + rng.normal(scale=0.04, size=(6, 5, 3))
    batched = env.compute_reward(achieved, desired, {})
    assert batched.shape == (6, 5) and batched.dtype == np.float32
    looped = np.array([[env.compute_reward(a, d, {}) for a, d in zip(ra, rd)] for ra, rd in zip(achieved, desired)])
    np.testing.assert_array_equal(batched, looped)
    assert set(np.unique(batched)) == {0.0, -1.0}  # both outcomes present
    np.testing.assert_array_equal(env.compute_reward(achieved, desired[0, 0], {}),  # broadcasting one goal
                                  env.compute_reward(achieved, np.broadcast_to(desired[0, 0], achieved.shape), {}))
    env.close()


def test_seeded_resets_repeat_and_differ():
    env = FetchGoalEnv(SCENES["FetchPickAndPlace"])
    first, _ = env.reset(seed=42)
    follow, _ = env.reset()
    again, _ = env.reset(seed=42)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    assert not np.array_equal(first["desired_goal"], follow["desired_goal"])
    other, _ = env.reset(seed=43)
    assert not np.array_equal(first["desired_goal"], other["desired_goal"])
    with pytest.raises(ValueError, match=r"action: expected shape \(4,\)"):
        env.step(np.zeros(3))
    env.close()


@pytest.mark.skipif(os.environ.get("MUJOCO_GL", "") not in ("", "glfw"), reason="an offscreen GL backend is set")
def test_render_without_opengl_fails_clearly():
    env = FetchGoalEnv(SCENES["FetchPush"], render_mode="rgb_array")
    env.reset(seed=0)
    try:
        frame = env.render()
    except RuntimeError as error:
        assert "MUJOCO_GL=egl" in str(error)
    else:  # a display exists after all
        assert frame.shape == (480, 480, 3)
    env.close()


_RENDER_SCRIPT = """
import numpy as np, gymnasium as gym, ghgg
from gymnasium.utils.env_checker import check_env
env = gym.make("ghgg/FetchPushLabyrinth-v0", render_mode="rgb_array")
env.reset(seed=0)
frame = env.render()
assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8 and frame.std() > 5, (frame.shape, frame.std())
check_env(env.unwrapped)  # including the render checks
print("rendered")
"""


def test_rgb_array_rendering_with_egl():
    probe = subprocess.run([sys.executable, "-c", "import mujoco; mujoco.GLContext(8, 8).make_current()"],
                           env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, timeout=60)
    if probe.returncode != 0:
        pytest.skip("no EGL on this machine")
    run = subprocess.run([sys.executable, "-W", "error::UserWarning", "-c", _RENDER_SCRIPT],
                         env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "rendered" in run.stdout, run.stderr[-2000:]


def test_a_registered_scene_of_ones_own_passes_check_env_with_its_time_limit():
    scene = SCENES["FetchPush"].replace(name="GymEnvOwnPush", max_episode_steps=7)
    gym_id = ghgg.register_scene(scene)
    try:
        assert gym_id == env_id("GymEnvOwnPush") and gym.spec(gym_id).max_episode_steps == 7
        env = gym.make(gym_id)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped, skip_render_check=True)
        env.reset(seed=0)
        assert [env.step(env.action_space.sample())[3] for _ in range(7)] == [False] * 6 + [True]
        assert env.unwrapped.scene == scene
        env.close()
    finally:
        gym.registry.pop(gym_id, None)
