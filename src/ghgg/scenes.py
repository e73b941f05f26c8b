"""Scenes as data: tables, obstacles, the graph field, start and goal distributions.

A `Scene` describes one task once; the simulator, the obstacle graph, goal sampling and the plots all read it.
All lengths are metres in the world frame of the Fetch robot assets (table top at z = 0.40). Boxes use the
MuJoCo convention: centre and half-sizes.

Built-in scenes (see `SCENES`):

| name                 | gripper | threshold | steps | obstacles                                   | δ_stop | lattice  |
|----------------------|---------|-----------|-------|---------------------------------------------|--------|----------|
| FetchPushLabyrinth   | blocked | 0.05      | 100   | three walls forming two pockets             | 0.3    | 31x31x11 |
| FetchPickObstacle    | free    | 0.05      | 100   | one wall across the table                   | 0.3    | 31x31x11 |
| FetchPickNoObstacle  | free    | 0.05      | 100   | none, goals 30 cm in the air                | 0.3    | 31x31x11 |
| FetchPickAndThrow    | free    | 0.06      | 100   | 2 x 4 bins on a second table (mujoco2 weld) | 0.9    | 51x51x7  |
| FetchPush            | blocked | 0.05      | 50    | none (Gymnasium-Robotics FetchPush)         | 0.3    | 31x31x11 |
| FetchPickAndPlace    | free    | 0.05      | 50    | none (Gymnasium-Robotics FetchPickAndPlace) | 0.3    | 31x31x11 |

δ_stop (`Scene.stop_fraction`, HGG's and G-HGG's) and the lattice (`Scene.graph_shape`, G-HGG's) are the paper's
settings: the scene
carries them, so that one Scene drives the simulator, the obstacle graph, the curriculum and the pictures
(`curriculum.stop_fraction` and `curriculum.graph_shape` override them for a run).

Version history: v0 (2026-12) the paper's numbers (G-HGG, Bing et al. 2021) and the Gymnasium-Robotics tasks.

A user scene is a TOML file, loaded with `ghgg.scene_check.load_scene("path.toml")`; it mirrors the dataclasses::

    name = "MyScene"
    gripper = "free"                       # "free" or "blocked"
    distance_threshold = 0.05
    max_episode_steps = 100
    stop_fraction = 0.3                    # HGG's and G-HGG's δ_stop (optional; default 0.3)
    graph_shape = [31, 31, 11]             # G-HGG's lattice n_x, n_y, n_z (optional; default 31 x 31 x 11)
    gripper_weld = "mujoco3"               # or "mujoco2", MuJoCo 2.x's stiffer weld (optional; default "mujoco3")
    arm_joint_limits = true                # false: the arm's joints unlimited, as MuJoCo 2.0 read the authors'
                                           # robot.xml (optional; default true)
    forward_after_step = true              # false: observe positions one substep old, as mujoco-py's MjSim.step
                                           # left them (optional; default true)
    finger_start = [0.0, 0.0271]           # the fingers' openings (right, left; 0 closed, 0.05 open) at every
                                           # reset (optional; default: closed, as the setup leaves them)
    gripper_start = [1.30, 0.95, 0.50]
    tables = [{ center = [1.3, 0.75, 0.2], half_size = [0.25, 0.35, 0.2] }]
    obstacles = [{ center = [1.3, 0.75, 0.475], half_size = [0.25, 0.04, 0.075] }]
    field = { center = [1.3, 0.75, 0.6], half_size = [0.25, 0.35, 0.2] }
    object_start = { center = [1.3, 0.95, 0.425], half_size = [0.06, 0.06, 0.0] }
    [goal]
    box = { center = [1.3, 0.55, 0.425], half_size = [0.2, 0.1, 0.0] }   # or: points = [[x, y, z], ...]

Every Scene is validated (`validate_scene`): besides types and ranges, no object start may put the cube (its
half-size included) inside a table or an obstacle, no goal may lie inside one, the goals must lie in the field,
and the gripper start and the object start region must be within the arm's reach (`gripper_reach`). A TOML
scene is also checked when it loads (`ghgg.scene_check.load_scene`): G-HGG's obstacle graph must join the start
region to the goal region. Each failure raises one SceneError line naming the file, the field, what was found
and the fix. `ghgg.scene_check.describe_scene` (``ghgg scenes my_scene.toml``) reports the fields, the graph and
the check; `ghgg.register_scene("my_scene.toml")` gives the scene a Gymnasium id ``ghgg/<name>-v0``.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

Vec3 = tuple[float, float, float]

TABLE_TOP_Z = 0.40
OBJECT_HALF_SIZE = 0.025
OBJECT_REST_Z = TABLE_TOP_Z + OBJECT_HALF_SIZE  # 0.425: centre of the cube resting on the table
FINGER_MAX_OPENING = 0.05  # m: the Fetch finger joints' range is [0, 0.05]


class SceneError(ValueError):
    """A scene description is invalid; the message names the field, what was found and what is allowed."""


class GripperMode(enum.Enum):
    """How the fingers behave: FREE follows the 4th action component; BLOCKED keeps them closed (pushing)."""

    FREE = "free"
    BLOCKED = "blocked"


class GripperWeld(enum.Enum):
    """How stiffly the mocap weld holds the gripper's orientation (`ghgg.sim.model.build_model`).

    MUJOCO3: this MuJoCo's weld (3.0 on): its rotation rows are regularised with the welded body's rotational
    inverse weight. MUJOCO2: the weld of MuJoCo 2.x, the authors' simulator (mujoco-py): the translational
    weight on all six rows, which holds the Fetch gripper's orientation about 16 times as stiffly (under random
    actions it tilts by up to 2–3° instead of 10–20°; ``results/pick_physics/mujoco_versions.md``). It changes
    nothing in how G-HGG learns FetchPickNoObstacle (``results/pick_noobstacle/mujoco2_weld/``). With this
    MuJoCo's weld, though, the gripper tips over by up to about 60° when the arm stretches out and reaches about 0.2 m
    farther (`gripper_reach`); on FetchPickAndThrow that decides which bins can be reached without a throw
    (``results/pick_physics/throw_versions.md``), and the built-in FetchPickAndThrow uses MUJOCO2.
    """

    MUJOCO3 = "mujoco3"
    MUJOCO2 = "mujoco2"


# The Scene's enum fields: their values in TOML and JSON (`scene_from_dict`, `scene_to_dict`).
_ENUM_FIELDS = (("gripper", GripperMode), ("gripper_weld", GripperWeld))


@dataclass(frozen=True)
class Box:
    """Axis-aligned box: centre (x, y, z) and half-sizes (hx, hy, hz), in metres."""

    center: Vec3
    half_size: Vec3

    @property
    def low(self) -> np.ndarray:
        return np.asarray(self.center, float) - np.asarray(self.half_size, float)

    @property
    def high(self) -> np.ndarray:
        return np.asarray(self.center, float) + np.asarray(self.half_size, float)

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether points[..., 3] lie inside the box grown by `margin` on every half-size (boundary included)."""
        points = np.asarray(points, float)
        return np.all((points >= self.low - margin) & (points <= self.high + margin), axis=-1)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n points uniform in the box, shape [n, 3]; a zero half-size gives the centre on that axis."""
        return rng.uniform(self.low, self.high, size=(n, 3))


@dataclass(frozen=True)
class GoalDistribution:
    """Target goals: uniform in `box`, or drawn uniformly from a discrete set of `points` (exactly one of them).

    `air_probability` reproduces FetchPickAndPlace: with that probability the goal's z is uniform in the box's
    z range, else it lies at the box's lowest z (on the table). For a box with zero z extent it has no effect.
    """

    box: Box | None = None
    points: tuple[Vec3, ...] = ()
    air_probability: float = 1.0

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n target goals, shape [n, 3]."""
        if self.box is None:
            points = np.asarray(self.points, float)
            return points[rng.integers(len(points), size=n)]
        goals = self.box.sample(rng, n)
        on_table = rng.uniform(size=n) >= self.air_probability
        goals[on_table, 2] = self.box.low[2]
        return goals

    def support(self) -> np.ndarray:
        """Corner points that bound the distribution, shape [k, 3] (the box's 8 corners, or the points)."""
        if self.box is None:
            return np.asarray(self.points, float)
        low, high = self.box.low, self.box.high
        return np.array([[(low, high)[i][0], (low, high)[j][1], (low, high)[k][2]]
                         for i in (0, 1) for j in (0, 1) for k in (0, 1)])

    def region(self) -> Box:
        """The smallest box containing every possible goal."""
        support = self.support()
        low, high = support.min(axis=0), support.max(axis=0)
        return Box(tuple(float(v) for v in (low + high) / 2), tuple(float(v) for v in (high - low) / 2))


@dataclass(frozen=True)
class Scene:
    """One manipulation task: static geometry, distributions, gripper mode and episode rules.

    Attributes:
        name: scene id; the Gymnasium id is ``ghgg/<name>-v0``.
        tables: boxes the object rests on (static).
        obstacles: static axis-aligned boxes the object must go around.
        field: the box over which G-HGG's lattice graph is built; encloses all reachable goals.
        object_start: initial object centre, uniform in this box (z = resting height).
        goal: target goal distribution.
        gripper: FREE (fingers follow the action) or BLOCKED (fingers closed, 4th action ignored).
        gripper_start: gripper site position (m) the arm is driven to before each episode.
        distance_threshold: success when ||object - goal|| < threshold (m).
        max_episode_steps: env steps per episode.
        object_min_gripper_distance: resample the object start until its xy is this far from the gripper (m).
        action_scale: gripper displacement per unit action per step (m).
        n_substeps: physics substeps per env step.
        timestep: physics timestep (s); env step time = n_substeps * timestep.
        object_half_size: half edge of the cube object (m).
        object_mass: mass of the cube (kg).
        stop_fraction: δ_stop of HGG and G-HGG: goal generation stops for good once more than this fraction of
            the exploration goals lies within the threshold of fresh target goals.
        graph_shape: G-HGG's lattice, points per axis (n_x, n_y, n_z) over `field`.
        gripper_weld: the mocap weld's rotational stiffness, this MuJoCo's or MuJoCo 2.x's (`GripperWeld`).
        arm_joint_limits: whether the ranges of the robot's joints (torso lift, head, shoulder, elbow, wrist flex)
            are enforced, as Gymnasium-Robotics' robot.xml says (``limited="true"``). The authors' robot.xml gives
            the same ranges without ``limited``, which MuJoCo 2.0 read as unlimited: False builds that. The
            fingers keep their limits either way. The torso's start (0) lies below its range (0.0386), so with
            limits it rises about 1 cm in an episode; without, it stays put.
        forward_after_step: whether a step ends with a forward pass, so that the positions it observes (grip site,
            object, object rotation) and the gripper_link pose the next action's mocap is anchored on describe
            the state after its last substep. The authors' mujoco-py ``MjSim.step`` ended without one, leaving the
            positions its last substep had computed before integrating, one substep (2 ms) old: False does that.
            Joint positions and velocities stay current either way, as mujoco-py read them from qpos and qvel. A
            blocked gripper's step ends with a forward pass anyway (Gymnasium's `_step_callback`), in both.
        finger_start: the finger joints' positions (right, left; m, 0 closed to 0.05 open) that every episode
            starts from, or None to keep them as the gripper's setup leaves them (closed, within 0.2 mm). The
            authors' `_env_setup` drags the gripper along the table while pressing it down, and the table's
            friction pulls the left finger open: 2.7 cm at the end of it under MuJoCo 2.3.7 on the pick scenes'
            start (results/start_states/). A blocked gripper's fingers are closed after every step.
    """

    name: str
    tables: tuple[Box, ...]
    obstacles: tuple[Box, ...]
    field: Box
    object_start: Box
    goal: GoalDistribution
    gripper: GripperMode
    gripper_start: Vec3
    distance_threshold: float = 0.05
    max_episode_steps: int = 100
    object_min_gripper_distance: float = 0.0
    action_scale: float = 0.05
    n_substeps: int = 20
    timestep: float = 0.002
    object_half_size: float = OBJECT_HALF_SIZE
    object_mass: float = 2.0
    stop_fraction: float = 0.3
    graph_shape: tuple[int, int, int] = (31, 31, 11)
    gripper_weld: GripperWeld = GripperWeld.MUJOCO3
    arm_joint_limits: bool = True
    forward_after_step: bool = True
    finger_start: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        validate_scene(self)

    @property
    def step_time(self) -> float:
        """Seconds of simulated time per env step (0.04 s by default)."""
        return self.n_substeps * self.timestep

    def sample_object_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n initial object centres [n, 3] from object_start, redrawn while closer (xy) to the gripper than
        object_min_gripper_distance (as Gymnasium-Robotics FetchPush)."""
        starts = self.object_start.sample(rng, n)
        gripper_xy = np.asarray(self.gripper_start[:2])
        too_close = np.linalg.norm(starts[:, :2] - gripper_xy, axis=-1) < self.object_min_gripper_distance
        while np.any(too_close):
            starts[too_close] = self.object_start.sample(rng, int(too_close.sum()))
            too_close = np.linalg.norm(starts[:, :2] - gripper_xy, axis=-1) < self.object_min_gripper_distance
        return starts

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Sparse reward over any leading axes: 0 where ||achieved - desired|| < threshold, else -1."""
        distance = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return -(distance >= self.distance_threshold).astype(np.float32)

    def is_success(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Boolean success over any leading axes."""
        distance = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return distance < self.distance_threshold

    def replace(self, **changes: Any) -> Scene:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


# --------------------------------------------------------------------------------------------------- validation

# The Fetch arm's reach: the farthest horizontal distance from the shoulder's pan axis (at SHOULDER_XY; the robot
# base stands where `ghgg.sim.batch.INITIAL_QPOS` puts it in every scene) that the grip site gets to when driven
# straight outwards at height z along the robot's x axis for 150 env steps (a P-controller on the grip site, as in
# tests/test_user_scenes.py; 0.4 and 0.8 rad to the side it gets up to 2.5 cm farther, hence REACH_TOLERANCE).
# It depends on the weld. This MuJoCo's (mujoco 4.0.1; 4.1.0 agrees to 1 mm) lets the gripper tip over near the
# limit, by 48° at the lowest height and 64° at 0.79 m, more above: it is the reach of a tipped gripper, and the
# grip lags its target by up to 5 cm there (it follows within 1 cm out to about 0.9 m). MuJoCo 2.x's weld
# (`GripperWeld.MUJOCO2`, measured under mujoco 4.1.0) keeps the gripper within 7° of upright, and the reach is
# 0.2 m shorter at the table, 0.4 m at z = 0.93. Its first row was measured at z = 0.418: the fingers rest on the
# table there. Driven outwards the grip rises no higher than the last row (1.344 m; 0.9664 m with the mujoco2
# weld, tabulated at 0.967); nearer the robot it gets higher, so a start above it is refused where the arm could
# get there.
SHOULDER_XY = (0.7245, 0.7441)
_REACH_Z = (0.413, 0.460, 0.507, 0.554, 0.601, 0.649, 0.696, 0.743, 0.790, 0.838, 0.885,
            0.932, 0.979, 1.026, 1.073, 1.120, 1.166, 1.213, 1.259, 1.304, 1.344)
_REACH = {  # weld: (heights z, reach at each)
    GripperWeld.MUJOCO3: (_REACH_Z, (1.012, 1.028, 1.040, 1.051, 1.059, 1.066, 1.070, 1.071, 1.071, 1.069, 1.065,
                                     1.059, 1.051, 1.041, 1.029, 1.015, 0.999, 0.981, 0.961, 0.939, 0.918)),
    GripperWeld.MUJOCO2: (_REACH_Z[:12] + (0.967,), (0.821, 0.824, 0.824, 0.821, 0.814, 0.805, 0.792, 0.776, 0.756,
                                                     0.732, 0.704, 0.671, 0.646)),
}
REACH_TOLERANCE = 0.03  # m: how far beyond the tabulated reach a gripper or object start may lie before refusal

_TOUCH = 1e-6  # m: boxes closer than this count as touching, not overlapping (a cube resting on a table)
_AXES = "xyz"


def gripper_reach(z: float, weld: GripperWeld = GripperWeld.MUJOCO3) -> float:
    """How far (m, horizontally from the shoulder axis at `SHOULDER_XY`) the grip site reaches at height z.

    Interpolated in the table measured with that gripper weld: 0 above its top height, the lowest
    measured height's value below it. The mujoco2 weld's reach is about 0.2 m shorter (the gripper does not tip).
    """
    heights, reach = _REACH[weld]
    return float(np.interp(z, heights, reach, right=0.0))


def weld_words(weld: GripperWeld) -> str:
    """' with the mujoco2 gripper weld' where the reach is the non-default weld's, else ''."""
    return "" if weld is GripperWeld.MUJOCO3 else f" with the {weld.value} gripper weld"


def shoulder_distance(points: np.ndarray) -> np.ndarray:
    """Horizontal distance (m) of points [..., 3] from the shoulder's pan axis: [...]."""
    return np.linalg.norm(np.asarray(points, float)[..., :2] - np.asarray(SHOULDER_XY), axis=-1)


def fmt(values: Any) -> str:
    """Plain numbers, e.g. (1.41, 0.56, 0.4): rounded to 0.1 mm, no numpy reprs."""
    return "(" + ", ".join(f"{round(float(v), 4) + 0.0:g}" for v in values) + ")"


def _span(low: np.ndarray, high: np.ndarray) -> str:
    return f"[{fmt(low)} .. {fmt(high)}]"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_vec3(values: Any) -> bool:
    return isinstance(values, (tuple, list)) and len(values) == 3 and all(_is_number(v) for v in values)


def _check_box(box: Box, where: str, *, allow_zero: bool) -> None:
    for attr in ("center", "half_size"):
        values = getattr(box, attr)
        if not _is_vec3(values):
            raise SceneError(f"{where}.{attr}: expected 3 finite numbers, found {values!r}")
    if allow_zero and any(h < 0 for h in box.half_size):
        raise SceneError(f"{where}.half_size: expected half-sizes >= 0 (0 = no spread on that axis), found "
                         f"{fmt(box.half_size)}")
    if not allow_zero and any(h <= 0 for h in box.half_size):
        raise SceneError(f"{where}.half_size: expected half-sizes > 0 (a solid box has extent on every axis), "
                         f"found {fmt(box.half_size)}")


def _static_boxes(scene: Scene) -> list[tuple[str, Box]]:
    return [(f"tables[{i}]", b) for i, b in enumerate(scene.tables)] + [
        (f"obstacles[{i}]", b) for i, b in enumerate(scene.obstacles)]


def _inside(low: np.ndarray, high: np.ndarray, box: Box, *, bottom_face: bool) -> bool:
    """Whether the closed region [low, high] reaches into the box's interior (touching a face does not count).

    With bottom_face, touching the box's bottom face counts: a goal on the table top under a wall is inside it.
    """
    reaches = (low < box.high - _TOUCH) & (high > box.low + _TOUCH)
    if bottom_face:
        reaches[2] = low[2] < box.high[2] - _TOUCH and high[2] > box.low[2] - _TOUCH
    return bool(np.all(reaches))


def _clearing_move(low: np.ndarray, high: np.ndarray, box: Box) -> str:
    """The shortest move of the region [low, high] along x or y that takes it out of the box, in words.

    Not along z: regions lie on tables, and lifting a start onto an obstacle's top is seldom what was meant.
    """
    moves = [(float(box.high[a] - low[a]), f"+{_AXES[a]}") for a in range(2)]
    moves += [(float(high[a] - box.low[a]), f"-{_AXES[a]}") for a in range(2)]
    distance, direction = min(moves)
    return f"{distance:.3g} m towards {direction}"


def _check_clear_of_static_boxes(scene: Scene) -> None:
    """Refuse an object start that could put the cube inside a table or obstacle, and goals inside one."""
    h = scene.object_half_size
    start = scene.object_start
    cube_low, cube_high = start.low - h, start.high + h  # everything a cube started in object_start can occupy
    for what, box in _static_boxes(scene):
        if _inside(cube_low, cube_high, box, bottom_face=False):
            bad_low, bad_high = np.maximum(start.low, box.low - h), np.minimum(start.high, box.high + h)
            raise SceneError(
                f"object_start: cube centres in {_span(bad_low, bad_high)} put the cube (half-size {h:g} m) inside "
                f"{what} {_span(box.low, box.high)}; every start must leave the cube clear of the tables and "
                f"obstacles. Move object_start {_clearing_move(cube_low, cube_high, box)}, or shrink it, or move "
                f"{what}")
    goal = scene.goal
    for what, box in _static_boxes(scene):
        if goal.box is not None and _inside(goal.box.low, goal.box.high, box, bottom_face=True):
            bad_low, bad_high = np.maximum(goal.box.low, box.low), np.minimum(goal.box.high, box.high)
            raise SceneError(
                f"goal.box: goals in {_span(bad_low, bad_high)} lie inside {what} {_span(box.low, box.high)}, where "
                f"the block cannot be. Move goal.box {_clearing_move(goal.box.low, goal.box.high, box)}, or shrink "
                f"it, or move {what}")
        for i, point in enumerate(np.asarray(goal.points, float).reshape(-1, 3)):
            if _inside(point, point, box, bottom_face=True):
                raise SceneError(f"goal.points[{i}]: {fmt(point)} lies inside {what} {_span(box.low, box.high)}, "
                                 f"where the block cannot be. Move it {_clearing_move(point, point, box)}, or "
                                 f"move {what}")


def _check_reach(scene: Scene) -> None:
    """Refuse a gripper start or an object start region the arm cannot reach (see `gripper_reach`)."""
    weld = scene.gripper_weld
    gripper = np.asarray(scene.gripper_start, float)
    distance, reach = float(shoulder_distance(gripper)), gripper_reach(gripper[2], weld)
    if distance > reach + REACH_TOLERANCE:
        raise SceneError(f"gripper_start: {fmt(gripper)} lies {distance:.3f} m from the Fetch shoulder axis "
                         f"{fmt(SHOULDER_XY)} (horizontally), beyond the arm's reach of {reach:.3f} m at z = "
                         f"{gripper[2]:g}{weld_words(weld)}; move it closer to the robot (the grip site rises no "
                         f"higher than {_REACH[weld][0][-1]} m)")
    start = scene.object_start
    # The region's corner farthest from the shoulder, at its lowest z.
    corners = np.array([(x, y, start.low[2]) for x in (start.low[0], start.high[0])
                        for y in (start.low[1], start.high[1])])
    far = corners[np.argmax(shoulder_distance(corners))]
    # The fingers still move a cube whose near face they reach, half a cube short of its centre.
    distance, reach = float(shoulder_distance(far)), gripper_reach(far[2], weld) + scene.object_half_size
    if distance > reach + REACH_TOLERANCE:
        raise SceneError(f"object_start: its corner {fmt(far)} lies {distance:.3f} m from the Fetch shoulder axis "
                         f"{fmt(SHOULDER_XY)} (horizontally), beyond the {reach:.3f} m at which the gripper still "
                         f"touches a cube{weld_words(weld)}; move or shrink object_start towards the robot")


def validate_scene(scene: Scene) -> None:
    """Raise SceneError naming the offending field for an inconsistent scene.

    Besides types and ranges: the goal distribution must lie in the field; no object start may put the cube
    (its half-size included) inside a table or an obstacle, and no goal may lie inside one; the gripper start
    and the object start region must be within the arm's reach (`gripper_reach`). The obstacle graph's
    reachability is checked by `ghgg.scene_check.check_scene` (when a TOML file loads), since it needs the graph.
    """
    if not scene.name or not isinstance(scene.name, str):
        raise SceneError(f"name: expected a non-empty string, found {scene.name!r}")
    for name, kind in _ENUM_FIELDS:
        if not isinstance(getattr(scene, name), kind):
            raise SceneError(f"{name}: expected one of {[m.value for m in kind]}, found {getattr(scene, name)!r}")
    if not scene.tables:
        raise SceneError("tables: at least one table is needed for the object to rest on")
    for i, table in enumerate(scene.tables):
        _check_box(table, f"tables[{i}]", allow_zero=False)
    for i, obstacle in enumerate(scene.obstacles):
        _check_box(obstacle, f"obstacles[{i}]", allow_zero=False)
    _check_box(scene.field, "field", allow_zero=False)
    _check_box(scene.object_start, "object_start", allow_zero=True)
    goal = scene.goal
    if (goal.box is None) == (len(goal.points) == 0):
        raise SceneError("goal: give exactly one of goal.box (uniform) or goal.points (discrete set)")
    if goal.box is not None:
        _check_box(goal.box, "goal.box", allow_zero=True)
    for i, point in enumerate(goal.points):
        if not _is_vec3(point):
            raise SceneError(f"goal.points[{i}]: expected 3 finite numbers, found {point!r}")
    if not (_is_number(goal.air_probability) and 0.0 <= goal.air_probability <= 1.0):
        raise SceneError(f"goal.air_probability: expected a number in [0, 1], found {goal.air_probability!r}")
    for name, value in (("distance_threshold", scene.distance_threshold),
                        ("action_scale", scene.action_scale),
                        ("timestep", scene.timestep),
                        ("object_half_size", scene.object_half_size),
                        ("object_mass", scene.object_mass)):
        if not (_is_number(value) and value > 0):
            raise SceneError(f"{name}: expected a number > 0, found {value!r}")
    for name, value in (("max_episode_steps", scene.max_episode_steps), ("n_substeps", scene.n_substeps)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise SceneError(f"{name}: expected an integer >= 1, found {value!r}")
    if not (_is_number(scene.object_min_gripper_distance) and scene.object_min_gripper_distance >= 0):
        raise SceneError(f"object_min_gripper_distance: expected a number >= 0, found "
                         f"{scene.object_min_gripper_distance!r}")
    if not _is_vec3(scene.gripper_start):
        raise SceneError(f"gripper_start: expected 3 finite numbers, found {scene.gripper_start!r}")
    if not (_is_number(scene.stop_fraction) and 0.0 <= scene.stop_fraction <= 1.0):
        raise SceneError(f"stop_fraction: expected a number in [0, 1] (G-HGG's δ_stop), found {scene.stop_fraction!r}")
    shape = scene.graph_shape
    if not (isinstance(shape, tuple) and len(shape) == 3
            and all(isinstance(n, int) and not isinstance(n, bool) and n >= 2 for n in shape)):
        raise SceneError(f"graph_shape: expected 3 integers >= 2 (lattice points n_x, n_y, n_z), found {shape!r}")
    for name in ("arm_joint_limits", "forward_after_step"):
        if not isinstance(getattr(scene, name), bool):
            raise SceneError(f"{name}: expected true or false, found {getattr(scene, name)!r}")
    fingers = scene.finger_start
    if fingers is not None and not (isinstance(fingers, tuple) and len(fingers) == 2
            and all(_is_number(q) and 0.0 <= q <= FINGER_MAX_OPENING for q in fingers)):
        raise SceneError(f"finger_start: expected 2 numbers in [0, {FINGER_MAX_OPENING}] (the right and left "
                         f"finger's opening, m), found {fingers!r}")

    field_box = scene.field
    outside = ~field_box.contains(goal.support(), margin=1e-9)
    if np.any(outside):
        corner = goal.support()[np.argmax(outside)]
        raise SceneError(f"goal: the goal distribution reaches {fmt(corner)}, outside the field "
                         f"{_span(field_box.low, field_box.high)}; enlarge `field` or shrink the goal distribution")
    _check_clear_of_static_boxes(scene)
    _check_reach(scene)


# ----------------------------------------------------------------------------------------------- built-in scenes

MAIN_TABLE = Box((1.30, 0.75, 0.20), (0.25, 0.35, 0.20))
PAPER_FIELD = Box((1.30, 0.75, 0.60), (0.25, 0.35, 0.20))


# Where the authors' gripper is at reset, and so the centre of their object-start distribution. Their `_env_setup`
# (mbrucker07/gym@0e011cf) sends the mocap to the site `init_center` at table-top height and lets the arm settle;
# the fingertips end on the table, the grip site 1.6 cm above it, and the object start is that xy ± 0.06 with no
# minimum gripper distance. Measured by running their XML files under mujoco 2.2 (the closest to their 2.0); we
# place the gripper there directly, since under mujoco 4 their Labyrinth setup no longer reaches the start pocket.
# (grip site x, y, z; object start centre x, y)
AUTHORS_START = {
    "FetchPushLabyrinth": ((1.2023, 0.9373, 0.4162), (1.2029, 0.9367)),
    "FetchPickObstacle": ((1.3009, 0.9480, 0.4163), (1.3010, 0.9475)),
    "FetchPickNoObstacle": ((1.3009, 0.9480, 0.4163), (1.3010, 0.9475)),
    "FetchPickAndThrow": ((1.3012, 0.7499, 0.4163), (1.3014, 0.7499)),
}


# The fingers' opening (right, left) that the authors' `_env_setup` leaves on the pick scenes whose gripper starts
# at the table's far side: it drags the fingertips 2 cm along the table while pressing them down, and friction
# pulls the left finger open (MuJoCo 2.3.2 and 2.3.7 alike; results/start_states/authors_setup.py). On
# FetchPickAndThrow the arm comes straight in and the finger opens by less than 1 mm: closed here.
AUTHORS_FINGER_START = (0.0, 0.0271)


def _paper_scene(name: str, **fields: Any) -> Scene:
    """The four paper scenes share the table and the start noise U(-0.06, 0.06) around the authors' gripper.

    The cube often starts overlapping the resting fingers (43 % of resets by more than 2 mm; the authors' files
    give 36-57 %); MuJoCo's soft contact pushes it out during the first steps, as in the authors' simulator
    (measured in results/start_states/: it slides at most 10 cm, never rises 1 cm, never leaves the table).
    """
    gripper_start, start_xy = AUTHORS_START[name]
    defaults = dict(
        tables=(MAIN_TABLE,),
        obstacles=(),
        field=PAPER_FIELD,
        object_start=Box((start_xy[0], start_xy[1], OBJECT_REST_Z), (0.06, 0.06, 0.0)),
        gripper=GripperMode.FREE,
        gripper_start=gripper_start,
        distance_threshold=0.05,
        max_episode_steps=100,
    )
    defaults.update(fields)
    return Scene(name=name, **defaults)


FETCH_PUSH_LABYRINTH = _paper_scene(
    "FetchPushLabyrinth",
    gripper=GripperMode.BLOCKED,
    obstacles=(Box((1.20, 0.75, 0.50), (0.11, 0.02, 0.10)),
               Box((1.07, 0.75, 0.50), (0.02, 0.35, 0.10)),
               Box((1.33, 0.75, 0.50), (0.02, 0.20, 0.10))),
    field=Box((1.30, 0.75, 0.50), (0.25, 0.35, 0.10)),
    goal=GoalDistribution(box=Box((1.20, 0.56, 0.40), (0.06, 0.06, 0.0))),
)

FETCH_PICK_OBSTACLE = _paper_scene(
    "FetchPickObstacle",
    obstacles=(Box((1.30, 0.75, 0.475), (0.25, 0.04, 0.075)),),
    goal=GoalDistribution(box=Box((1.30, 0.55, 0.40), (0.20, 0.10, 0.0))),
    finger_start=AUTHORS_FINGER_START,
)

FETCH_PICK_NO_OBSTACLE = _paper_scene(
    "FetchPickNoObstacle",
    goal=GoalDistribution(box=Box((1.30, 0.55, 0.70), (0.20, 0.10, 0.0))),
    finger_start=AUTHORS_FINGER_START,
)

_BIN_WALLS = tuple(Box((x, 0.75, 0.45), (0.01, 0.35, 0.05)) for x in (1.56, 1.725, 1.89)) + tuple(
    Box((1.725, y, 0.45), (0.175, 0.01, 0.05)) for y in (0.41, 0.58, 0.75, 0.92, 1.09))

FETCH_PICK_AND_THROW = _paper_scene(
    "FetchPickAndThrow",
    tables=(MAIN_TABLE, Box((1.725, 0.75, 0.20), (0.175, 0.35, 0.20))),
    obstacles=_BIN_WALLS,
    field=Box((1.475, 0.75, 0.60), (0.425, 0.35, 0.20)),
    goal=GoalDistribution(points=tuple((x, y, 0.40) for x in (1.6375, 1.8125)
                                       for y in (0.4875, 0.6625, 0.8375, 1.0125))),
    distance_threshold=0.06,
    stop_fraction=0.9,
    graph_shape=(51, 51, 7),
    # The authors' simulator's weld. With this MuJoCo's, the tipping gripper reaches over the near bins and the
    # block is carried there, not thrown: agents then fill all eight bins, and score 0.06-0.14 under MuJoCo 2.x
    # (results/pick_physics/throw_versions.md). Under 2.x's weld every bin lies beyond the reach and needs a
    # throw, as in the authors' runs (results/pick_and_throw/).
    gripper_weld=GripperWeld.MUJOCO2,
)

# Gymnasium-Robotics FetchPush-v4 / FetchPickAndPlace-v4: the gripper starts at about (1.34, 0.75, 0.53),
# object and goal within 0.15 of it, the object at least 0.1 from the gripper in xy, 50 steps.
STANDARD_GRIPPER_START = (1.3419, 0.7491, 0.5554)

FETCH_PUSH = Scene(
    name="FetchPush",
    tables=(MAIN_TABLE,),
    obstacles=(),
    field=Box((1.30, 0.75, 0.60), (0.25, 0.35, 0.20)),
    object_start=Box((1.3419, 0.7491, OBJECT_REST_Z), (0.15, 0.15, 0.0)),
    goal=GoalDistribution(box=Box((1.3419, 0.7491, OBJECT_REST_Z), (0.15, 0.15, 0.0))),
    gripper=GripperMode.BLOCKED,
    gripper_start=STANDARD_GRIPPER_START,
    max_episode_steps=50,
    object_min_gripper_distance=0.1,
)

FETCH_PICK_AND_PLACE = FETCH_PUSH.replace(
    name="FetchPickAndPlace",
    field=Box((1.30, 0.75, 0.65), (0.25, 0.35, 0.25)),
    goal=GoalDistribution(box=Box((1.3419, 0.7491, OBJECT_REST_Z + 0.225), (0.15, 0.15, 0.225)),
                          air_probability=0.5),
    gripper=GripperMode.FREE,
)

SCENES: dict[str, Scene] = {scene.name: scene for scene in (
    FETCH_PUSH_LABYRINTH, FETCH_PICK_OBSTACLE, FETCH_PICK_NO_OBSTACLE, FETCH_PICK_AND_THROW,
    FETCH_PUSH, FETCH_PICK_AND_PLACE)}
PAPER_SCENES = ("FetchPushLabyrinth", "FetchPickObstacle", "FetchPickNoObstacle", "FetchPickAndThrow")


# ------------------------------------------------------------------------------------------------------ loading

_SCENE_KEYS = {f.name for f in dataclasses.fields(Scene)}
_REQUIRED_KEYS = {"name", "tables", "field", "object_start", "goal", "gripper", "gripper_start"}
_BOX_KEYS = {"center", "half_size"}
_GOAL_KEYS = {"box", "points", "air_probability"}
_BOX_FORM = "{ center = [x, y, z], half_size = [hx, hy, hz] }"


def _unknown(found: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(found) - allowed)
    if unknown:
        hints = [f"{close[0]!r} for {key!r}" for key in unknown
                 if (close := difflib.get_close_matches(key, allowed, n=1, cutoff=0.7))]
        hint = f" (did you mean {', '.join(hints)}?)" if hints else ""
        raise SceneError(f"{where}: unknown key(s) {unknown}{hint}; allowed keys are {sorted(allowed)}")


def _vec3(raw: Any, where: str, form: str = "[x, y, z]") -> Vec3:
    if not _is_vec3(raw):
        raise SceneError(f"{where}: expected 3 numbers {form}, found {raw!r}")
    return tuple(float(v) for v in raw)  # type: ignore[return-value]


def _box(raw: Any, where: str) -> Box:
    if not isinstance(raw, dict):
        raise SceneError(f"{where}: expected a table {_BOX_FORM}, found {raw!r}")
    _unknown(raw, _BOX_KEYS, where)
    missing = sorted(_BOX_KEYS - set(raw))
    if missing:
        raise SceneError(f"{where}: missing key(s) {missing}; expected {_BOX_FORM}")
    return Box(_vec3(raw["center"], f"{where}.center"), _vec3(raw["half_size"], f"{where}.half_size", "[hx, hy, hz]"))


def _boxes(raw: Any, where: str) -> tuple[Box, ...]:
    if not isinstance(raw, list):
        raise SceneError(f"{where}: expected an array of boxes [{_BOX_FORM}, ...], found {raw!r}")
    return tuple(_box(b, f"{where}[{i}]") for i, b in enumerate(raw))


def _goal(raw: Any) -> GoalDistribution:
    if not isinstance(raw, dict):
        raise SceneError(f"goal: expected a table with `box` = {_BOX_FORM} or `points` = [[x, y, z], ...], "
                         f"found {raw!r}")
    _unknown(raw, _GOAL_KEYS, "goal")
    points = raw.get("points", [])
    if not isinstance(points, list):
        raise SceneError(f"goal.points: expected an array of points [[x, y, z], ...], found {points!r}")
    return GoalDistribution(
        box=_box(raw["box"], "goal.box") if "box" in raw else None,
        points=tuple(_vec3(p, f"goal.points[{i}]") for i, p in enumerate(points)),
        air_probability=raw.get("air_probability", 1.0))  # validate_scene checks it


def scene_from_dict(raw: dict[str, Any], where: str | None = None) -> Scene:
    """Build and validate a Scene from plain data (as parsed from TOML).

    Raises:
        SceneError: naming the field (``obstacles[0].center: ...``), prefixed with ``where`` (e.g. the file).
    """
    try:
        if not isinstance(raw, dict):
            raise SceneError(f"expected a table of scene fields, found {raw!r}")
        _unknown(raw, _SCENE_KEYS, "scene")
        missing = sorted(_REQUIRED_KEYS - set(raw))
        if missing:
            raise SceneError(f"scene: missing key(s) {missing}")
        values = dict(raw)
        values["tables"] = _boxes(raw["tables"], "tables")
        values["obstacles"] = _boxes(raw.get("obstacles", []), "obstacles")
        values["field"] = _box(raw["field"], "field")
        values["object_start"] = _box(raw["object_start"], "object_start")
        values["goal"] = _goal(raw["goal"])
        for name, kind in _ENUM_FIELDS:
            if name in raw:
                options = [m.value for m in kind]
                if raw[name] not in options:
                    raise SceneError(f"{name}: expected one of {options}, found {raw[name]!r}")
                values[name] = kind(raw[name])
        values["gripper_start"] = _vec3(raw["gripper_start"], "gripper_start")
        for key, length, form in (("finger_start", 2, "2 numbers [right, left]"),
                                  ("graph_shape", 3, "3 integers [n_x, n_y, n_z]")):
            if key in raw:  # validate_scene checks the entries
                if not (isinstance(raw[key], list) and len(raw[key]) == length):
                    raise SceneError(f"{key}: expected {form}, found {raw[key]!r}")
                values[key] = tuple(raw[key])
        return Scene(**values)
    except SceneError as error:
        if where is None:
            raise
        raise SceneError(f"{where}: {error}") from None


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """Plain data (JSON/TOML-able) that `scene_from_dict` turns back into an equal Scene."""
    def box(b: Box) -> dict[str, list[float]]:
        return {"center": list(b.center), "half_size": list(b.half_size)}

    raw = {f.name: getattr(scene, f.name) for f in dataclasses.fields(Scene)}
    raw["tables"] = [box(b) for b in scene.tables]
    raw["obstacles"] = [box(b) for b in scene.obstacles]
    raw["field"] = box(scene.field)
    raw["object_start"] = box(scene.object_start)
    goal: dict[str, Any] = {"air_probability": scene.goal.air_probability}
    if scene.goal.box is not None:
        goal["box"] = box(scene.goal.box)
    else:
        goal["points"] = [list(p) for p in scene.goal.points]
    raw["goal"] = goal
    for name, _ in _ENUM_FIELDS:
        raw[name] = getattr(scene, name).value
    raw["gripper_start"] = list(scene.gripper_start)
    raw["graph_shape"] = list(scene.graph_shape)
    if scene.finger_start is None:
        del raw["finger_start"]  # TOML has no null; a missing key reads back as None
    else:
        raw["finger_start"] = list(scene.finger_start)
    return raw
