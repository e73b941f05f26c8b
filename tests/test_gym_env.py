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
from ghgg.envs.sim import FetchGoalEnv, env_id, gl, register_envs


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


def test_an_opengl_backend_that_makes_no_context_fails_in_one_line_with_the_fix():
    with pytest.raises(gl.GLUnavailable) as caught:
        gl.find_gl(("nonsense",))
    message = str(caught.value)
    assert "\n" not in message and message.startswith("no offscreen OpenGL context: MUJOCO_GL=nonsense failed (")
    assert message.endswith(gl.GL_PACKAGES) and isinstance(caught.value, RuntimeError)


# What a user without a display does: no MUJOCO_GL, no DISPLAY, mujoco imported before the env is made.
_HEADLESS = {key: value for key, value in os.environ.items()
             if key not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")}

_HEADLESS_CHECK = """
import os, sys, warnings
import numpy as np, gymnasium as gym, ghgg
from gymnasium.utils.env_checker import check_env
env = gym.make("ghgg/FetchPushLabyrinth-v0", render_mode="rgb_array")
assert "mujoco" in sys.modules and os.environ.get("MUJOCO_GL") == CHOSEN  # unset: too late to choose one now
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    check_env(env)  # the render checks included
unexpected = [str(w.message) for w in caught if "different from the unwrapped" not in str(w.message)]
assert not unexpected, unexpected
env.reset(seed=0)
frame = env.render()
assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8 and frame.std() > 5, (frame.shape, frame.std())
print("rendered with", env.unwrapped._renderer.backend)
env.close()
"""


def _offscreen_backend() -> str:
    try:
        return gl.find_gl()
    except gl.GLUnavailable:
        pytest.skip("no offscreen OpenGL (EGL or OSMesa) on this machine")


@pytest.mark.parametrize("user_sets_mujoco_gl", [False, True])
def test_check_env_with_rgb_array_rendering_passes_headless(user_sets_mujoco_gl):
    # Without MUJOCO_GL the env finds a backend itself; one the user sets is the one used.
    backend = _offscreen_backend()
    env = {**_HEADLESS, "MUJOCO_GL": backend} if user_sets_mujoco_gl else _HEADLESS
    script = _HEADLESS_CHECK.replace("CHOSEN", repr(backend) if user_sets_mujoco_gl else "None")
    run = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and f"rendered with {backend}" in run.stdout, run.stderr[-2000:]


_SAME_FRAMES = """
import mujoco, numpy as np
from ghgg.envs.scenes import SCENES
from ghgg.envs.sim import FetchBatch, gl
from ghgg.envs.sim.gym_env import CAMERA
batch = FetchBatch(SCENES["FetchPickAndThrow"], 1, nthread=1)
batch.reset(seed=3)
data = batch.get_data(0)
camera = mujoco.MjvCamera()
camera.distance, camera.azimuth, camera.elevation = CAMERA["distance"], CAMERA["azimuth"], CAMERA["elevation"]
camera.lookat[:] = CAMERA["lookat"]
frames = []
for renderer in (mujoco.Renderer(batch.model, 240, 320), gl.Renderer(batch.model, 240, 320, backend="BACKEND")):
    renderer.update_scene(data, camera=camera)
    frames.append(renderer.render())
    renderer.close()
assert frames[0].shape == frames[1].shape == (240, 320, 3) and frames[0].std() > 5
assert np.array_equal(frames[0], frames[1]), np.abs(frames[0].astype(int) - frames[1]).max()
print("same")
"""


def test_the_envs_renderer_draws_the_frames_mujocos_renderer_draws():
    backend = _offscreen_backend()
    run = subprocess.run([sys.executable, "-c", _SAME_FRAMES.replace("BACKEND", backend)],
                         env={**_HEADLESS, "MUJOCO_GL": backend}, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "same" in run.stdout, run.stderr[-2000:]


_NO_RENDER_MODE = """
import os, sys
import numpy as np, gymnasium as gym, ghgg
env = gym.make("ghgg/FetchPush-v0")
env.reset(seed=0)
env.step(np.zeros(4, np.float32))
env.close()
touched = sorted(m for m in sys.modules if m.split(".")[0] == "OpenGL" or m in ("mujoco.egl", "mujoco.osmesa"))
assert not touched and "MUJOCO_GL" not in os.environ, (touched, os.environ.get("MUJOCO_GL"))
print("untouched")
"""


def test_without_a_render_mode_no_opengl_is_touched():
    run = subprocess.run([sys.executable, "-c", _NO_RENDER_MODE], env=_HEADLESS, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0 and "untouched" in run.stdout, run.stderr[-2000:]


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
