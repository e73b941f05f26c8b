"""`ghgg video`: test episodes of a trained, scripted or random policy, rendered offscreen to an MP4 or a GIF.

Frames come from MuJoCo's own renderer (`mujoco.Renderer`) on an offscreen OpenGL context: EGL, or OSMesa where
EGL cannot make one. MuJoCo fixes its backend from ``MUJOCO_GL`` when it is first imported, and a backend that
failed cannot be swapped for another in the same process, so `select_gl` tries each candidate in a short
subprocess and sets ``MUJOCO_GL`` before this process imports mujoco (`ghgg.envs.sim.gl`, shared with the env).

Each frame is the scene from Gymnasium's Fetch camera (`ghgg.envs.sim.gym_env.CAMERA`; ``view="top"``: from high
above the table's far edge, framing the graph field, where the walls of a maze read as a map), with the goal
(red sphere) and the obstacles, above a banner giving the policy, the episode, the step and whether the block is at the goal.
Episodes are drawn as the trainer's test episodes (`ghgg.runs.loading.evaluate_run`): object starts, then goals, from
``np.random.default_rng(seed)``.

Files: ``.mp4`` through imageio with imageio-ffmpeg, whose wheel ships an ffmpeg binary
(``pip install 'ghgg[video]'``); ``.gif`` through Pillow alone, with every other step left out by default to keep
it small (3 FetchPushLabyrinth episodes at 256 px: about 1 MB).
"""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ghgg.core import agent
from ghgg.envs import scripted, sim  # ghgg.envs.sim loads mujoco on the first use of one of its attributes
from ghgg.envs.scenes import TABLE_TOP_Z, GripperMode, Scene
from ghgg.envs.sim import gl  # imports no mujoco: select_gl can still choose
from ghgg.runs.loading import load_agent
from ghgg.training.rollout import EVAL_SEED

GL_BACKENDS = gl.GL_BACKENDS  # offscreen backends, in the order tried
GL_PACKAGES = gl.GL_PACKAGES
BANNER = 32  # banner height (px) under the rendered image; 256 + 32 is a multiple of 16, as H.264 encoders want
FPS = 25  # real time: one env step is 0.04 s in every built-in scene


class RenderError(RuntimeError):
    """No offscreen OpenGL context, or no encoder for the requested file type."""


def select_gl(candidates: tuple[str, ...] = GL_BACKENDS) -> str:
    """Set ``MUJOCO_GL`` to the first candidate that makes an OpenGL context here (`find_gl`), and return it.

    A ``MUJOCO_GL`` already set is kept as it is (the user chose it), and so is whatever mujoco chose if it was
    imported before this call (the choice cannot be changed then; `make_renderer` will say if it fails).
    """
    try:
        return gl.select_gl(candidates)
    except gl.GLUnavailable as error:
        raise RenderError(str(error)) from None


@contextlib.contextmanager
def _quiet_fork() -> Iterator[None]:
    """Without JAX's warning on fork: the children here (the GL probe, ffmpeg) exec at once and use no JAX."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="os.fork", category=RuntimeWarning)
        yield


def find_gl(candidates: tuple[str, ...] = GL_BACKENDS) -> str:
    """The first ``MUJOCO_GL`` value of `candidates` with which a fresh process makes an OpenGL context.

    Raises:
      RenderError: none does; the one-line message gives each failure and the packages that provide them.
    """
    try:
        return gl.find_gl(candidates)
    except gl.GLUnavailable as error:
        raise RenderError(str(error)) from None


# ---------------------------------------------------------------------------------------------------- policies


class Policy(Protocol):
    """One env's observation dict {observation (25,), achieved_goal (3,), desired_goal (3,)} -> action (4,)."""

    label: str

    def reset(self) -> None: ...

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray: ...


class AgentPolicy:
    """The deterministic policy π(o, g) of a trained agent (no exploration noise), as in the test episodes."""

    def __init__(self, state: Any, label: str) -> None:
        self.state, self.label = state, label

    def reset(self) -> None:
        pass

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:

        return np.asarray(agent.act(self.state, obs["observation"][None], obs["desired_goal"][None]))[0]


class RandomPolicy:
    """Uniform random actions in [-1, 1]^4, from its own seeded generator."""

    label = "random"

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        pass

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=4)


class ScriptedPolicy:
    """A scripted controller of `ghgg.envs.scripted` driving one env: `Push` with a blocked gripper, `PickAndPlace`
    with a free one (a fresh controller each episode)."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.push = scene.gripper is GripperMode.BLOCKED
        self.label = "scripted push" if self.push else "scripted pick and place"
        self.reset()

    def reset(self) -> None:
        self.controller = (scripted.Push if self.push else scripted.PickAndPlace)(self.scene, 1)

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.controller(obs["observation"][None], obs["desired_goal"][None])[0]


def load_agent_policy(run_dir: Path, which: str = "latest") -> tuple[Scene, AgentPolicy, int | None]:
    """A run's scene and its latest or best agent as a policy, loaded as `ghgg.runs.loading.evaluate_run` does
    (`ghgg.runs.loading.load_agent`: the newest complete checkpoint, its files checked against the manifest)."""

    config, scene, state, iteration = load_agent(Path(run_dir), which)
    label = f"{config.method.value} s{config.seed} {which} it {iteration}"
    return scene, AgentPolicy(state, label), iteration


# ---------------------------------------------------------------------------------------------------- recording


@dataclass
class Recording:
    """Frames of some episodes, with what each shows.

    frames[k] is (size + BANNER, size, 3) uint8; states[k] the env's ``mjSTATE_INTEGRATION`` row at that frame
    (``mujoco.mj_setState`` loads it), goals[k] its goal, steps[k] its (episode, step, at goal).
    """

    frames: list[np.ndarray] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    goals: list[np.ndarray] = field(default_factory=list)
    steps: list[tuple[int, int, bool]] = field(default_factory=list)
    successes: list[bool] = field(default_factory=list)  # per episode, at its last step


def frame_steps(horizon: int, every: int) -> list[int]:
    """The steps shown of an episode of `horizon` steps: 0, every, 2 every, ..., and always the last one."""
    if every < 1:
        raise ValueError(f"--every: expected an integer >= 1, found {every}")
    steps = list(range(0, horizon + 1, every))
    return steps if steps[-1] == horizon else steps + [horizon]


VIEWS = ("fetch", "top")


def make_camera(scene: Scene | None = None, view: str = "fetch"):
    """Gymnasium's Fetch camera, as `FetchGoalEnv.render` uses it ("fetch"), or one looking down at the scene's
    field from 75° above its far side, the robot at the top of the picture ("top")."""
    import mujoco


    camera = mujoco.MjvCamera()
    if view == "fetch":
        camera.distance, camera.azimuth, camera.elevation = (sim.CAMERA[key] for key in ("distance", "azimuth", "elevation"))
        camera.lookat[:] = sim.CAMERA["lookat"]
    elif view == "top" and scene is not None:
        area = scene.field
        camera.lookat[:] = (area.center[0], area.center[1], TABLE_TOP_Z)
        camera.distance = max(0.9, 3.2 * max(area.half_size[:2]))  # the field fills the frame
        camera.azimuth, camera.elevation = 180.0, -75.0
    else:
        raise ValueError(f"--view: expected one of {list(VIEWS)} (top needs the scene), found {view!r}")
    return camera


def make_renderer(model, size: int):
    """A `mujoco.Renderer` of size x size pixels, with a clear error where no OpenGL context can be made."""
    import mujoco

    model.vis.global_.offwidth = max(model.vis.global_.offwidth, size)
    model.vis.global_.offheight = max(model.vis.global_.offheight, size)
    try:
        with warnings.catch_warnings():  # GLFW warns before failing without a display; the error says it all
            warnings.simplefilter("ignore")
            return mujoco.Renderer(model, size, size)
    except Exception as error:  # noqa: BLE001  (GLFW, EGL and OSMesa each raise their own type)
        raise RenderError(f"no OpenGL context with MUJOCO_GL={os.environ.get('MUJOCO_GL', '(unset: glfw)')} "
                          f"({type(error).__name__}: {error}); run `ghgg video`, which picks egl or osmesa, or set "
                          f"MUJOCO_GL=egl or osmesa before mujoco is imported. {GL_PACKAGES}") from error


def banner(width: int, title: str, line: str, success: bool) -> np.ndarray:
    """A (BANNER, width, 3) strip: the title, then the step line in green when at the goal, else white."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.new("RGB", (width, BANNER), (24, 24, 24))
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=12)
    draw.text((4, 1), title, fill=(200, 200, 200), font=font)
    draw.text((4, 16), line, fill=(90, 230, 90) if success else (240, 240, 240), font=font)
    return np.asarray(image)


def record(scene: Scene, policy: Policy, *, episodes: int = 3, seed: int = EVAL_SEED, every: int = 1,
           size: int = 256, view: str = "fetch") -> Recording:
    """Run `episodes` test episodes of `policy` and render every `every`-th step (see `frame_steps`)."""
    import mujoco


    if episodes < 1:
        raise ValueError(f"--episodes: expected an integer >= 1, found {episodes}")
    if size < 64 or size % 16:
        raise ValueError(f"--size: expected a multiple of 16 (as H.264 encoders want) >= 64, found {size}")
    rng = np.random.default_rng(seed)
    starts, goals = scene.sample_object_starts(rng, episodes), scene.goal.sample(rng, episodes)
    env = sim.FetchBatch(scene, 1, nthread=1)
    model, camera = env.model, make_camera(scene, view)  # the batch steps a copy of env.model: moving the goal site is safe
    goal_site = sim.id_of(model, mujoco.mjtObj.mjOBJ_SITE, sim.GOAL_SITE)
    horizon = scene.max_episode_steps
    shown = set(frame_steps(horizon, every))
    renderer = make_renderer(model, size)
    out = Recording()
    try:
        for episode in range(episodes):
            obs = env.reset(object_positions=starts[episode:episode + 1], goals=goals[episode:episode + 1])
            obs = {key: value[0] for key, value in obs.items()}
            policy.reset()
            success = bool(scene.is_success(obs["achieved_goal"], obs["desired_goal"]))
            model.site_pos[goal_site] = goals[episode]
            for step in range(horizon + 1):
                if step in shown:
                    data = env.get_data(0)
                    mujoco.mj_forward(model, data)
                    renderer.update_scene(data, camera=camera)
                    line = (f"episode {episode + 1}/{episodes}  step {step}/{horizon}  "
                            f"{'at goal' if success else 'not at goal'}")
                    out.frames.append(np.concatenate(
                        [renderer.render(), banner(size, f"{scene.name}  {policy.label}", line, success)]))
                    out.states.append(env.get_states()[0])
                    out.goals.append(goals[episode].copy())
                    out.steps.append((episode, step, success))
                if step < horizon:
                    result = env.step(np.asarray(policy(obs), np.float64)[None])
                    obs = {key: value[0] for key, value in result.observation.items()}
                    success = bool(result.success[0])
            out.successes.append(success)
    finally:
        renderer.close()
        env.close()
    return out


def check_output(path: Path) -> str:
    """The format of an output file name, "mp4" or "gif", where this machine can write it.

    Raises:
      ValueError: another suffix.
      RenderError: an .mp4 where imageio or imageio-ffmpeg is not installed.
    """
    import importlib.util

    suffix = Path(path).suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise ValueError(f"--out {path}: expected a file name ending in .mp4 or .gif, found {suffix or 'no suffix'}")
    if suffix == ".mp4" and not mp4_available():
        missing = [name for name in ("imageio", "imageio_ffmpeg") if importlib.util.find_spec(name) is None]
        raise RenderError(f"{path}: an .mp4 needs imageio and imageio-ffmpeg (its wheel ships ffmpeg); {missing} "
                          "not installed here: pip install 'ghgg[video]', or write a .gif")
    return suffix[1:]


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> None:
    """Frames to an .mp4 (H.264 through imageio-ffmpeg) or a .gif (Pillow, one palette per frame, looping)."""
    path = Path(path)
    kind = check_output(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "gif":
        from PIL import Image

        images = [Image.fromarray(frame) for frame in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    else:
        import imageio.v2 as imageio

        with _quiet_fork(), imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=16,
                                               ffmpeg_log_level="error") as writer:
            for frame in frames:
                writer.append_data(frame)


def mp4_available() -> bool:
    """Whether .mp4 files can be written here (imageio with imageio-ffmpeg)."""
    import importlib.util

    return all(importlib.util.find_spec(name) is not None for name in ("imageio", "imageio_ffmpeg"))
