"""The scene model: boxes, goal distributions, `Scene`, and the checks every Scene passes when it is made."""


from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ghgg.envs.scenes.reach import (
    REACH_TOLERANCE,
    SHOULDER_XY,
    gripper_reach,
    highest_reach,
    shoulder_distance,
    weld_words,
)

Vec3 = tuple[float, float, float]

TABLE_TOP_Z = 0.40
OBJECT_HALF_SIZE = 0.025
OBJECT_REST_Z = TABLE_TOP_Z + OBJECT_HALF_SIZE  # 0.425: centre of the cube resting on the table
FINGER_MAX_OPENING = 0.05  # m: the Fetch finger joints' range is [0, 0.05]

# MuJoCo's compiler refuses a moving body whose mass or any principal inertia is not above mjMINVAL (mjmodel.h;
# `ghgg.envs.sim` tests it against mujoco.mjMINVAL). The cube's inertia is (2/3) m h² about each axis.
MUJOCO_MINVAL = 1e-15
MAX_SUBSTEPS = 1000  # a reset runs 10 x n_substeps MuJoCo steps, counted in a 32-bit int by mj_step
MAX_TIMESTEP = 0.01  # s: 5 x the default; MuJoCo softens a contact to last >= 2 timesteps, the walls' 4 ms 5-fold
MAX_ACTION_SCALE = 0.5  # m per env step: half the table's length
MIN_START_ACCEPTANCE = 0.01  # share of object_start that object_min_gripper_distance must leave (see below)
START_REDRAWS = 10_000  # rounds of redrawing in Scene.sample_object_starts: (1 - 0.01)^10000 ~ 1e-44 to fail


class SceneError(ValueError):
    """A scene description is invalid; the message names the field, what was found and what is allowed."""


class GripperMode(enum.Enum):
    """How the fingers behave: FREE follows the 4th action component; BLOCKED keeps them closed (pushing)."""

    FREE = "free"
    BLOCKED = "blocked"


class GripperWeld(enum.Enum):
    """How stiffly the mocap weld holds the gripper's orientation (`ghgg.envs.sim.model.build_model`).

    MUJOCO3: this MuJoCo's weld (3.0 on): its rotation rows are regularised with the welded body's rotational
    inverse weight. MUJOCO2: the weld of MuJoCo 2.x, the authors' simulator (mujoco-py): the translational
    weight on all six rows, which holds the Fetch gripper's orientation far more stiffly. Under this MuJoCo's weld
    the gripper tips when the arm stretches out and so reaches farther (`gripper_reach` has a table per weld),
    which decides which of FetchPickAndThrow's bins can be reached without a throw; the built-in FetchPickAndThrow
    uses MUJOCO2.
    """

    MUJOCO3 = "mujoco3"
    MUJOCO2 = "mujoco2"


# The enum fields of Scene and ScenePhysics: their values in TOML and JSON (`scene_from_dict`, `scene_to_dict`).
_ENUM_FIELDS = (("gripper", GripperMode),)
_PHYSICS_ENUM_FIELDS = (("gripper_weld", GripperWeld),)


@dataclass(frozen=True)
class ScenePhysics:
    """How the simulator reproduces the authors' (MuJoCo 2.x under mujoco-py), apart from the task itself.

    Each switch changes the simulation of the same scene, never what is asked of the agent; the defaults are this
    MuJoCo's and Gymnasium-Robotics', and a scene names the authors' where its results depend on them.

    Attributes:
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
            friction pulls the left finger open on the pick scenes whose gripper starts at the table's far side
            (`AUTHORS_FINGER_START`). A blocked gripper's fingers are closed after every step.
    """

    gripper_weld: GripperWeld = GripperWeld.MUJOCO3
    arm_joint_limits: bool = True
    forward_after_step: bool = True
    finger_start: tuple[float, float] | None = None


PHYSICS_FIELDS = tuple(f.name for f in dataclasses.fields(ScenePhysics))
"""The names of ScenePhysics' fields, which `Scene.replace` and scene files also take at the top level."""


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
        physics: the simulator's fidelity switches (`ScenePhysics`: gripper weld, arm joint limits, the forward
            pass after a step, the fingers' start), which change how the scene is simulated, not the task.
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
    physics: ScenePhysics = ScenePhysics()

    def __post_init__(self) -> None:
        validate_scene(self)

    @property
    def step_time(self) -> float:
        """Seconds of simulated time per env step (0.04 s by default)."""
        return self.n_substeps * self.timestep

    def sample_object_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n initial object centres [n, 3] from object_start, redrawn while closer (xy) to the gripper than
        object_min_gripper_distance (as Gymnasium-Robotics FetchPush).

        Validation leaves at least `MIN_START_ACCEPTANCE` of object_start far enough, so the redrawing ends; it
        is bounded anyway (`START_REDRAWS` rounds), and raises SceneError rather than loop for ever.
        """
        starts = self.object_start.sample(rng, n)
        gripper_xy = np.asarray(self.gripper_start[:2])
        too_close = np.linalg.norm(starts[:, :2] - gripper_xy, axis=-1) < self.object_min_gripper_distance
        for _ in range(START_REDRAWS):
            if not np.any(too_close):
                return starts
            starts[too_close] = self.object_start.sample(rng, int(too_close.sum()))
            too_close = np.linalg.norm(starts[:, :2] - gripper_xy, axis=-1) < self.object_min_gripper_distance
        if not np.any(too_close):
            return starts
        raise SceneError(f"object_min_gripper_distance: after {START_REDRAWS} redraws {int(too_close.sum())} of "
                         f"{n} object starts still lay within {self.object_min_gripper_distance:g} m (xy) of "
                         f"gripper_start {fmt(self.gripper_start)}; lower object_min_gripper_distance or move "
                         "object_start away from the gripper")

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Sparse reward over any leading axes: 0 where ||achieved - desired|| < threshold, else -1."""
        distance = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return -(distance >= self.distance_threshold).astype(np.float32)

    def is_success(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Boolean success over any leading axes."""
        distance = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return distance < self.distance_threshold

    def replace(self, **changes: Any) -> Scene:
        """A copy with some fields changed (validated again); `ScenePhysics`' fields may be given by their own
        names (``scene.replace(gripper_weld=GripperWeld.MUJOCO2)``), into `physics`."""
        physics = {name: changes.pop(name) for name in PHYSICS_FIELDS if name in changes}
        if physics:
            changes["physics"] = dataclasses.replace(changes.get("physics", self.physics), **physics)
        return dataclasses.replace(self, **changes)


# --------------------------------------------------------------------------------------------------- validation

_TOUCH = 1e-6  # m: boxes closer than this count as touching, not overlapping (a cube resting on a table)
_AXES = "xyz"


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
    weld = scene.physics.gripper_weld
    gripper = np.asarray(scene.gripper_start, float)
    distance, reach = float(shoulder_distance(gripper)), gripper_reach(gripper[2], weld)
    if distance > reach + REACH_TOLERANCE:
        raise SceneError(f"gripper_start: {fmt(gripper)} lies {distance:.3f} m from the Fetch shoulder axis "
                         f"{fmt(SHOULDER_XY)} (horizontally), beyond the arm's reach of {reach:.3f} m at z = "
                         f"{gripper[2]:g}{weld_words(weld)}; move it closer to the robot (the grip site rises no "
                         f"higher than {highest_reach(weld)} m)")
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


def start_acceptance(scene: Scene) -> tuple[float, float]:
    """(share of object_start's xy far enough from the gripper start, the largest distance that keeps
    `MIN_START_ACCEPTANCE` of it), measured on a 201 x 201 grid over the region (a line or a point if flat)."""
    start = scene.object_start
    axes = [np.linspace(start.low[a], start.high[a], 201 if start.high[a] > start.low[a] else 1) for a in (0, 1)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    distance = np.linalg.norm(grid - np.asarray(scene.gripper_start[:2], float), axis=-1)
    share = float(np.mean(distance >= scene.object_min_gripper_distance))
    return share, float(np.quantile(distance, 1.0 - MIN_START_ACCEPTANCE))


def _check_physics_ranges(scene: Scene) -> None:
    """Refuse values that MuJoCo cannot build or step (an episode too long for memory is the run's check,
    `ghgg.training.config.check_with_scene`, which knows the run's sizes)."""
    for name, value, limit, unit in (("timestep", scene.timestep, MAX_TIMESTEP, " s"),
                                     ("action_scale", scene.action_scale, MAX_ACTION_SCALE, " m per step")):
        if value > limit:
            raise SceneError(f"{name}: expected at most {limit:g}{unit}, found {value!r}")
    if scene.n_substeps > MAX_SUBSTEPS:
        raise SceneError(f"n_substeps: expected an integer from 1 to {MAX_SUBSTEPS}, found {scene.n_substeps!r}")
    h, mass = scene.object_half_size, scene.object_mass
    lightest = MUJOCO_MINVAL / min(1.0, 2.0 / 3.0 * h * h)
    if mass <= lightest:
        raise SceneError(f"object_mass: {mass:g} kg is too light for MuJoCo's compiler, which needs the cube's mass "
                         f"and inertia (2/3 x mass x {h:g}² m²) above {MUJOCO_MINVAL:g}; use more than "
                         f"{lightest:.3g} kg (the built-in scenes' cube weighs 2 kg)")


def _check_min_gripper_distance(scene: Scene) -> None:
    """Refuse a minimum gripper distance that too few object starts satisfy (they are redrawn until one does)."""
    if scene.object_min_gripper_distance <= 0:
        return
    share, largest = start_acceptance(scene)
    if share < MIN_START_ACCEPTANCE:
        raise SceneError(f"object_min_gripper_distance: {scene.object_min_gripper_distance:g} m: only {share:.1%} "
                         f"of object_start lies that far from gripper_start's {fmt(scene.gripper_start[:2])} in xy, "
                         f"and a start is redrawn until it does; at least {MIN_START_ACCEPTANCE:.0%} must. Use at "
                         f"most {math.floor(largest * 1000) / 1000:g} m, or move object_start away from the gripper")


def _check_physics_switches(physics: Any) -> None:
    if not isinstance(physics, ScenePhysics):
        raise SceneError(f"physics: expected a ScenePhysics, found {physics!r}")
    for name, kind in _PHYSICS_ENUM_FIELDS:
        if not isinstance(getattr(physics, name), kind):
            raise SceneError(f"physics.{name}: expected one of {[m.value for m in kind]}, "
                             f"found {getattr(physics, name)!r}")
    for name in ("arm_joint_limits", "forward_after_step"):
        if not isinstance(getattr(physics, name), bool):
            raise SceneError(f"physics.{name}: expected true or false, found {getattr(physics, name)!r}")
    fingers = physics.finger_start
    if fingers is not None and not (isinstance(fingers, tuple) and len(fingers) == 2
            and all(_is_number(q) and 0.0 <= q <= FINGER_MAX_OPENING for q in fingers)):
        raise SceneError(f"physics.finger_start: expected 2 numbers in [0, {FINGER_MAX_OPENING}] (the right and "
                         f"left finger's opening, m), found {fingers!r}")


def validate_scene(scene: Scene) -> None:
    """Raise SceneError naming the offending field for an inconsistent scene.

    Besides types and ranges (timestep, n_substeps and action_scale bounded, the cube heavy
    enough for MuJoCo's compiler, and `object_min_gripper_distance` leaving at least `MIN_START_ACCEPTANCE` of the
    object start region to draw from): the goal distribution must lie in the field; no object start may put the cube
    (its half-size included) inside a table or an obstacle, and no goal may lie inside one; the gripper start
    and the object start region must be within the arm's reach (`gripper_reach`). The obstacle graph's
    reachability is checked by `ghgg.envs.checks.check_scene` (when a TOML file loads), since it needs the graph.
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
    _check_physics_switches(scene.physics)

    field_box = scene.field
    outside = ~field_box.contains(goal.support(), margin=1e-9)
    if np.any(outside):
        corner = goal.support()[np.argmax(outside)]
        raise SceneError(f"goal: the goal distribution reaches {fmt(corner)}, outside the field "
                         f"{_span(field_box.low, field_box.high)}; enlarge `field` or shrink the goal distribution")
    _check_physics_ranges(scene)
    _check_min_gripper_distance(scene)
    _check_clear_of_static_boxes(scene)
    _check_reach(scene)
