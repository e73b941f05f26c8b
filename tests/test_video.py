"""`ghgg video`: offscreen episodes of a trained run to a GIF and an MP4, frames checked against MuJoCo directly.

Rendering runs in subprocesses: MuJoCo fixes its OpenGL backend at import, and this test process may already have
imported it without an offscreen one.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from ghgg.analysis.video import RenderError, ScriptedPolicy, find_gl, frame_steps, make_camera
from ghgg.core.agent import AgentConfig
from ghgg.envs.checks import load_scene
from ghgg.envs.sim import FetchBatch
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig

SIZE = 128  # frame width; frames are SIZE + 32 (banner) high

# A trained agent of one tiny FetchPush iteration: its actions are whatever the network gives, which is all a
# video needs.
TINY_RUN = TrainConfig(scene="FetchPush", method="her", iterations=1, seed=2, episodes_per_iteration=2,
                       rollout_batch=2, warmup_steps=0, updates_per_episode=2, target_update_every=2, eval_episodes=2,
                       agent=AgentConfig(hidden_size=32, batch_size=16))

# Re-records the CLI's episodes (they are deterministic) for their simulator states, renders state K directly with
# mujoco.Renderer from the Gymnasium camera (with and without the goal marker), and saves that beside the recorded
# frame and frame K of the GIF.
DIRECT_RENDER = """
import sys
import mujoco, numpy as np
from PIL import Image
from ghgg.analysis import video
from ghgg.envs.sim.gym_env import CAMERA
from ghgg.envs.sim.model import GOAL_SITE, build_model
run_dir, gif, k, size, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
scene, policy, _ = video.load_agent_policy(run_dir, "latest")
recording = video.record(scene, policy, episodes=2, seed=7, every=2, size=size)
model = build_model(scene)
data = mujoco.MjData(model)
mujoco.mj_setState(model, data, recording.states[k], mujoco.mjtState.mjSTATE_INTEGRATION)
model.site_pos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, GOAL_SITE)] = recording.goals[k]
mujoco.mj_forward(model, data)
camera = mujoco.MjvCamera()
camera.distance, camera.azimuth, camera.elevation = CAMERA["distance"], CAMERA["azimuth"], CAMERA["elevation"]
camera.lookat[:] = CAMERA["lookat"]
renderer = mujoco.Renderer(model, size, size)
renderer.update_scene(data, camera=camera)
direct = renderer.render().copy()
model.site_rgba[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, GOAL_SITE), 3] = 0.0  # the goal hidden
renderer.update_scene(data, camera=camera)
without_goal = renderer.render().copy()
renderer.close()
image = Image.open(gif)
image.seek(k)
np.savez(out, direct=direct, without_goal=without_goal, recorded=recording.frames[k],
         from_file=np.asarray(image.convert("RGB")), step=recording.steps[k][1])
"""


def offscreen_gl():
    try:
        return find_gl()
    except RenderError as error:
        pytest.skip(f"no offscreen OpenGL on this machine: {error}")


def ghgg_video(*args, cwd):
    env = {key: value for key, value in os.environ.items() if key != "MUJOCO_GL"}  # let `ghgg video` choose
    run = subprocess.run([sys.executable, "-m", "ghgg.cli", "video", *args], cwd=cwd, env=env, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("video") / "run"
    TrainingRun.create(TINY_RUN, run_dir, sim_threads=1).run(progress=False)
    return run_dir


def test_video_of_a_run_is_the_simulated_episodes_from_the_gymnasium_camera(tiny_run, tmp_path):
    backend = offscreen_gl()
    result = ghgg_video(str(tiny_run), "--episodes", "2", "--seed", "7", "--size", str(SIZE), "--out", "v.gif",
                        cwd=tmp_path)
    per_episode = len(frame_steps(50, 2))  # the GIF default leaves out every other step: 0, 2, ..., 50
    assert per_episode == 26 and result["frames"] == 2 * per_episode and result["gl"] in ("egl", "osmesa")
    assert result["policy"] == "her s2 latest it 1" and len(result["successes"]) == 2
    gif = tmp_path / "v.gif"
    assert gif.stat().st_size == result["bytes"] < 2_000_000
    with Image.open(gif) as image:
        assert image.n_frames == 2 * per_episode and image.size == (SIZE, SIZE + 32)

    k = per_episode + 5  # the second episode, step 10
    subprocess.run([sys.executable, "-c", DIRECT_RENDER, str(tiny_run), str(gif), str(k), str(SIZE),
                    str(tmp_path / "frame.npz")], env={**os.environ, "MUJOCO_GL": backend}, check=True, timeout=300)
    frames = np.load(tmp_path / "frame.npz")
    assert frames["step"] == 10
    direct = frames["direct"].astype(int)
    recorded, from_file = frames["recorded"][:SIZE].astype(int), frames["from_file"][:SIZE].astype(int)
    assert np.abs(recorded - direct).max() <= 2  # the same state and camera, rendered twice
    difference = np.abs(from_file - direct)
    assert difference.mean() < 4 and np.percentile(difference, 99) < 40  # the GIF's 256-colour palette
    goal = np.abs(direct - frames["without_goal"]).max(axis=-1) > 30  # the goal sphere's pixels
    assert goal.sum() >= 2 and np.all(direct[goal][:, 0] > direct[goal][:, 1:].max(axis=1))  # in view, and red
    banner = frames["from_file"][SIZE:]
    assert banner.max() > 200 and banner.shape == (32, SIZE, 3)  # text on the dark strip


def test_mp4_of_a_scripted_policy_without_a_run(tmp_path):
    offscreen_gl()
    import imageio.v3 as iio

    result = ghgg_video("--scene", "FetchPush", "--policy", "scripted", "--episodes", "1", "--every", "5",
                        "--size", str(SIZE), "--view", "top", "--out", "push.mp4", cwd=tmp_path)
    frames = iio.imread(tmp_path / "push.mp4", plugin="FFMPEG")
    assert frames.shape == (len(frame_steps(50, 5)), SIZE + 32, SIZE, 3) == (11, 160, 128, 3)
    assert result["frames"] == 11 and result["policy"] == "scripted push" and result["successes"] == [True]


def test_a_video_without_out_goes_under_out_videos_and_is_named_on_stderr(tmp_path):
    offscreen_gl()
    env = {key: value for key, value in os.environ.items() if key != "MUJOCO_GL"}
    run = subprocess.run([sys.executable, "-m", "ghgg.cli", "video", "--scene", "FetchPush", "--policy", "random",
                          "--episodes", "1", "--every", "25", "--size", "64", "--seed", "3"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    [written] = [p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file()]
    assert written.parent.as_posix() == "out/videos" and written.stem == "FetchPush-random-seed3"
    assert f"wrote {written.as_posix()}" in run.stderr.splitlines()
    assert json.loads(run.stdout.strip().splitlines()[-1])["out"] == written.as_posix()


def test_the_top_view_frames_the_scene_field_from_above():
    scene = load_scene("FetchPickAndThrow")
    camera = make_camera(scene, "top")
    np.testing.assert_allclose(camera.lookat, (*scene.field.center[:2], 0.40))
    assert camera.elevation == -75.0 and camera.distance == pytest.approx(3.2 * 0.425)
    with pytest.raises(ValueError, match=r"--view: expected one of \['fetch', 'top'\]"):
        make_camera(scene, "side")


def test_no_offscreen_backend_names_the_packages():
    with pytest.raises(RenderError, match=r"MUJOCO_GL=nonesuch failed .*libegl1.*libosmesa6.*PyOpenGL"):
        find_gl(("nonesuch",))


@pytest.mark.parametrize("scene_name, label, at_least", [
    ("FetchPush", "scripted push", 4), ("FetchPickAndPlace", "scripted pick and place", 4),
    ("FetchPickObstacle", "scripted pick and place", 4)])
def test_scripted_policies_do_their_task(scene_name, label, at_least):
    scene = load_scene(scene_name)
    env = FetchBatch(scene, 1, nthread=1)
    rng = np.random.default_rng(0)
    starts, goals = scene.sample_object_starts(rng, 5), scene.goal.sample(rng, 5)
    successes = 0
    for start, goal in zip(starts, goals):
        act = ScriptedPolicy(scene)
        assert act.label == label
        obs = {key: value[0] for key, value in env.reset(object_positions=start[None], goals=goal[None]).items()}
        for _ in range(scene.max_episode_steps):
            result = env.step(act(obs)[None])
            obs = {key: value[0] for key, value in result.observation.items()}
        successes += bool(result.success[0])
    assert successes >= at_least, f"{scene_name}: {successes} of 5"
