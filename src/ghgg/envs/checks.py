"""A scene checked against what G-HGG needs, and loaded by name or from a TOML file.

`load_scene` gives a built-in scene by name, or reads a TOML scene file (`ghgg.envs.scenes` describes the format),
validates it and checks it with `check_scene`: G-HGG's obstacle graph (`ghgg.core.graph.ObstacleGraph` on the
scene's lattice, obstacles grown by `ghgg.core.graph.GRAPH_MARGIN`) must join the object start region to the goal
region. `check_scene` also measures the graph distance from the start to the goal and how far the goals lie
beyond the arm's reach; `describe_scene` puts it all in words (``ghgg scenes my_scene.toml``).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse.csgraph

from ghgg.core.graph import (
    GRAPH_MARGIN,
    GraphError,
    ObstacleGraph,
    density_failures,
    density_fix,
    density_message,
    object_slides,
    raised_obstacles,
)
from ghgg.envs.scenes import (
    SCENES,
    SHOULDER_XY,
    Box,
    Scene,
    SceneError,
    Vec3,
    fmt,
    gripper_reach,
    scene_from_dict,
    shoulder_distance,
    weld_words,
)


def load_scene(name_or_path: str | Path) -> Scene:
    """A built-in scene by name, or a user scene from a TOML file (validated, then checked by `check_scene`).

    Raises:
        SceneError: an unknown name, a missing or invalid file; the message starts with the file's path.
    """
    if str(name_or_path) in SCENES:
        return SCENES[str(name_or_path)]
    path = Path(name_or_path)
    if path.suffix == ".toml":
        if not path.is_file():
            raise SceneError(f"scene file {path} does not exist")
        try:
            raw = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as error:
            raise SceneError(f"scene file {path} is not valid TOML: {error}") from error
        scene = scene_from_dict(raw, where=str(path))
        try:
            check_scene(scene)
        except SceneError as error:
            raise SceneError(f"{path}: {error}") from None
        return scene
    raise SceneError(f"unknown scene {str(name_or_path)!r}; built-in scenes are {sorted(SCENES)}, "
                     "or give the path of a .toml scene file")


CHECK_MAX_LATTICE = 200_000  # lattice points beyond which the check builds no graph (it would take seconds)


@dataclass(frozen=True)
class SceneCheck:
    """What `check_scene` found about a scene's G-HGG obstacle graph and the arm's reach.

    Attributes:
        default_shape: the lattice G-HGG uses by default (the scene's `graph_shape`).
        density: the default lattice's density failures, described (empty when it is fine enough).
        shape: the lattice the reachability check used (None when none was built); the default, made fine
            enough for the obstacles, or twice as fine where only that joins the start and goal regions.
        spacing, n_lattice, n_free, n_edges: that lattice's spacing (m), points, free points and edges.
        graph_distance: graph distance (m) from the object start centre to the goal region centre.
        euclidean_distance: the straight distance between the same points (m).
        goal_point_distances: for a discrete goal set, the graph distance to each goal point (m).
        limit_goal: the goal (a corner of the goal region, or a point) nearest to or farthest beyond the arm's
            reach; goal_reach: its horizontal distance from the shoulder axis and the reach at its height (m).
        notes: what G-HGG training needs beyond the defaults, or could not be checked.
        raised_obstacles: the obstacles the graph raises to the field's top because the block is only pushed
            (`ghgg.core.graph.graph_obstacles`): a path goes round them, never over them.
        graph_distance_text: graph_distance in words (`ObstacleGraph.distance_text`): a length, or why there is
            none; goal_point_texts: the same for each goal point.
    """

    default_shape: tuple[int, int, int]
    density: tuple[str, ...]
    shape: tuple[int, int, int] | None
    spacing: tuple[float, float, float] | None = None
    n_lattice: int = 0
    n_free: int = 0
    n_edges: int = 0
    graph_distance: float | None = None
    euclidean_distance: float | None = None
    goal_point_distances: tuple[float, ...] = ()
    limit_goal: Vec3 = (0.0, 0.0, 0.0)
    goal_reach: tuple[float, float] = (0.0, 0.0)
    notes: tuple[str, ...] = ()
    raised_obstacles: tuple[int, ...] = ()
    graph_distance_text: str = ""
    goal_point_texts: tuple[str, ...] = ()


_TOUCH = 1e-6  # m: as in the scene validation, a goal touching an obstacle's side is beside it, not on it


def _check_goals_off_obstacle_tops(scene: Scene) -> None:
    """Refuse goals on (or above) an obstacle's top when the block is only pushed: it cannot be lifted there."""
    goal = scene.goal
    regions = ([("goal.box", goal.box.low, goal.box.high)] if goal.box is not None else
               [(f"goal.points[{i}]", p, p) for i, p in enumerate(np.asarray(goal.points, float).reshape(-1, 3))])
    for index, box in enumerate(scene.obstacles):
        for what, low, high in regions:
            over_footprint = np.all((low[:2] < box.high[:2] - _TOUCH) & (high[:2] > box.low[:2] + _TOUCH))
            if over_footprint and high[2] > box.high[2] - _TOUCH:
                bad_low, bad_high = np.maximum(low, box.low), np.minimum(high, box.high)
                bad_low[2], bad_high[2] = max(low[2], box.high[2]), high[2]
                raise SceneError(f"{what}: goals in [{fmt(bad_low)} .. {fmt(bad_high)}] lie on top of obstacles"
                                 f"[{index}] [{fmt(box.low)} .. {fmt(box.high)}], where a block pushed along the "
                                 f"table (gripper = \"blocked\") cannot climb. Move {what} off the obstacle's top, "
                                 f"or set gripper = \"free\" so that the block can be lifted")


def _region_vertices(graph: Any, box: Box) -> np.ndarray:
    """The graph vertices the points of `box` map to (per-axis rounding, then snapping, as G-HGG maps goals)."""
    # Samples no farther apart than the lattice spacing land in every lattice cell the box touches.
    counts = [1 if e <= 0 else int(math.ceil(e / s)) + 1
              for e, s in zip(box.high - box.low, graph.spacing)]
    axes = [np.linspace(lo, hi, n) for lo, hi, n in zip(box.low, box.high, counts)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return np.unique(graph.nearest_vertex(points))


def check_scene(scene: Scene) -> SceneCheck:
    """Check what validation alone cannot: that G-HGG's obstacle graph joins the start and goal regions.

    Builds `ghgg.core.graph.ObstacleGraph` on the scene's lattice (`Scene.graph_shape`, made fine enough for the
    obstacles if the density criterion fails; twice as fine if only that joins the regions), and requires every
    vertex that an object start or a goal maps to to lie in one connected part of the graph. Also measures the graph
    distance from the start centre to the goal centre and how far the goals lie beyond the arm's reach (with the
    scene's gripper weld, `ghgg.envs.scenes.gripper_reach`). A block pushed by a blocked gripper cannot be lifted:
    its graph raises every obstacle to the field's top (`ghgg.core.graph.graph_obstacles`), so a low wall across
    the table walls the goals off, and a goal on an obstacle's top is refused.

    Raises:
        SceneError: ``goal: no path through the obstacle graph ...`` naming a start and a goal it cannot join;
            ``goal.box: goals ... lie on top of obstacles[i]`` for a pushed block.
    """
    goal = scene.goal
    if object_slides(scene):
        _check_goals_off_obstacle_tops(scene)
    support = goal.support()
    weld = scene.physics.gripper_weld
    beyond = shoulder_distance(support) - np.array([gripper_reach(z, weld) for z in support[:, 2]])
    far_goal = support[np.argmax(beyond)]
    limit_goal = tuple(float(v) for v in far_goal)
    goal_reach = (float(shoulder_distance(far_goal)), gripper_reach(far_goal[2], weld))
    default = scene.graph_shape
    failures = density_failures(scene, default, GRAPH_MARGIN)
    fine_enough = density_fix(default, failures)
    density = tuple(f.describe() for f in failures)
    notes = []
    if failures:  # G-HGG's graph refuses this lattice at train time with the same words
        notes.append(density_message(default, failures))
    # A block held at the grip site succeeds within distance_threshold of the goal.
    if goal_reach[0] > goal_reach[1] + scene.distance_threshold:
        # With goal points (bins), how many lie out of reach is what tells a carrying task from a throwing one.
        count = (f"; {int(np.sum(beyond > scene.distance_threshold))} of the {len(support)} goal points lie beyond "
                 "reach" if goal.box is None else "")
        notes.append(f"the goal {fmt(far_goal)} lies {goal_reach[0]:.3f} m from the shoulder axis, beyond the "
                     f"arm's reach of {goal_reach[1]:.3f} m at its height{weld_words(weld)} (plus the "
                     f"{scene.distance_threshold:g} m success threshold): the block gets there only pushed or "
                     f"thrown{count}")

    shapes = [tuple(fine_enough), tuple(2 * n - 1 for n in fine_enough)]
    for attempt, shape in enumerate(shapes):
        if math.prod(shape) > CHECK_MAX_LATTICE:
            unjoined = (f"the start and goal regions are not joined on the lattice {_shape(shapes[0])}; "
                        if attempt else "")
            notes.append(f"reachability not checked: {unjoined}the lattice {_shape(shape)} has {math.prod(shape)} "
                         f"points, more than the check builds ({CHECK_MAX_LATTICE})")
            return SceneCheck(default, density, None, limit_goal=limit_goal, goal_reach=goal_reach,
                              notes=tuple(notes), raised_obstacles=raised_obstacles(scene))
        try:
            graph = ObstacleGraph(scene, shape=shape, margin=GRAPH_MARGIN, dtype=np.float64)
        except GraphError as error:
            raise SceneError(f"graph: {error}") from None
        _, labels = scipy.sparse.csgraph.connected_components(graph.csgraph, directed=False)
        starts = _region_vertices(graph, scene.object_start)
        goals = (_region_vertices(graph, goal.box) if goal.box is not None
                 else np.unique(graph.nearest_vertex(np.asarray(goal.points, float))))
        if np.unique(labels[np.concatenate([starts, goals])]).size == 1:
            break
    else:
        start = starts[0]
        other_goals = goals[labels[goals] != labels[start]]
        if other_goals.size:
            start_point, goal_point = graph.vertex_positions[[start, other_goals[0]]]
        else:  # every goal is joined to `start`, so some other start is joined to none
            start_point, goal_point = graph.vertex_positions[[starts[labels[starts] != labels[start]][0], goals[0]]]
        # A passage this wide keeps a line of free points of the default lattice between its walls.
        default_spacing = (scene.field.high - scene.field.low) / (np.asarray(shapes[0]) - 1)
        passage = 2 * GRAPH_MARGIN + float(np.max(default_spacing))
        # A pushed block's graph has every obstacle raised to the field's top: a low wall closes the way too.
        why, where, lift = ((" (the gripper is blocked: the block is pushed along the table, round the obstacles, "
                             "never over them)", " at table height", ", or set gripper = \"free\" to lift the block")
                            if graph.slides else ("", "", ""))
        raise SceneError(f"goal: no path through the obstacle graph joins the object start region (its lattice "
                         f"point {fmt(start_point)}) to the goal region (its lattice point {fmt(goal_point)}) on "
                         f"the lattices {_shape(shapes[0])} and {_shape(shapes[1])} with obstacles grown by "
                         f"{GRAPH_MARGIN} m: the obstacles wall the goals off from the starts{why}. Open a passage "
                         f"wider than {passage:.3f} m between them{where}, or move goal / object_start{lift}")
    if attempt == 1:
        notes.append(f"the start and goal regions are joined only on the finer lattice {_shape(shape)} (a narrow "
                     f"passage); G-HGG needs curriculum.graph_shape={_shape(shape)} (or graph_shape = "
                     f"{list(shape)} in the scene)")
    start_centre = np.asarray(scene.object_start.center, float)
    goal_centre = np.asarray(goal.region().center, float)
    point_distances = () if goal.box is not None else tuple(
        float(d) for d in graph.distance(start_centre, np.asarray(goal.points, float)))
    graph_distance = float(graph.distance(start_centre, goal_centre[None])[0])
    return SceneCheck(
        default_shape=default, density=density, shape=shape, spacing=tuple(float(s) for s in graph.spacing),
        n_lattice=graph.n_lattice, n_free=graph.n_free, n_edges=int(graph.n_edges),
        graph_distance=graph_distance,
        graph_distance_text=graph.distance_text(start_centre, goal_centre, graph_distance,
                                                names=("object start centre", "goal region centre")),
        goal_point_texts=tuple(graph.distance_text(start_centre, point, d, names=("object start centre", "point"))
                               for point, d in zip(np.asarray(goal.points, float), point_distances)),
        euclidean_distance=float(np.linalg.norm(goal_centre - start_centre)),
        goal_point_distances=point_distances, limit_goal=limit_goal, goal_reach=goal_reach, notes=tuple(notes),
        raised_obstacles=graph.raised_obstacles)


def _shape(shape: Any) -> str:
    return "x".join(str(int(n)) for n in shape)


def describe_scene(scene: Scene) -> str:
    """A plain-text description of a scene and of its `check_scene` results (for ``ghgg scenes FILE``).

    Raises:
        SceneError: as `check_scene`.
    """
    check = check_scene(scene)
    box = lambda b: f"centre {fmt(b.center)} half-size {fmt(b.half_size)}"  # noqa: E731
    goal = scene.goal
    lines = [f"scene {scene.name}: gripper {scene.gripper.value}, {scene.max_episode_steps} steps per episode, "
             f"success within {scene.distance_threshold:g} m, cube half-size {scene.object_half_size:g} m, "
             f"gripper weld {scene.physics.gripper_weld.value}"
             + ("" if scene.physics.arm_joint_limits else ", arm joints unlimited")
             + ("" if scene.physics.forward_after_step else ", positions observed one substep old (mujoco-py)"),
             f"  (G-)HGG        stop fraction {scene.stop_fraction:g}, G-HGG lattice {_shape(scene.graph_shape)}",
             f"  gripper start  {fmt(scene.gripper_start)}"
             + ("" if scene.physics.finger_start is None
                else f", fingers open {fmt(scene.physics.finger_start)} (right, left)")]
    lines += [f"  tables[{i}]      {box(b)}" for i, b in enumerate(scene.tables)]
    lines += [f"  obstacles[{i}]   {box(b)}" for i, b in enumerate(scene.obstacles)]
    lines += [f"  field          {box(scene.field)}",
              f"  object start   {box(scene.object_start)}"]
    if goal.box is not None:
        # air_probability means something only where the box has height: else every goal is at its one z.
        p = goal.air_probability
        air = ("" if goal.box.half_size[2] <= 0 else ", z uniform over the box" if p == 1
               else ", always at the box's lowest z" if p == 0
               else f", z uniform over the box with probability {p:g}, else at its lowest z")
        lines.append(f"  goal           {box(goal.box)}{air}")
    else:
        lines.append(f"  goal           one of {len(goal.points)} points: "
                     + ", ".join(fmt(p) for p in goal.points))
    if check.shape is None:
        lines.append(f"graph: not built (the scene's lattice {_shape(check.default_shape)})")
    else:
        lines.append(f"graph: lattice {_shape(check.shape)} (spacing {fmt(check.spacing)} m), {check.n_lattice} "
                     f"points, {check.n_free} free, {check.n_edges} edges, obstacles grown by {GRAPH_MARGIN} m")
        if check.raised_obstacles:
            lines.append("  pushed block: "
                         + ", ".join(f"obstacles[{i}]" for i in check.raised_obstacles)
                         + f" raised to the field's top (z = {float(scene.field.high[2]):g}), so that paths go "
                           "round them, not over them")
        lines.append(f"  density: {'fine' if not check.density else 'too coarse at ' + _shape(check.default_shape)}")
        lines += [f"    {d}" for d in check.density]
        lines.append("  reachability: every goal is joined to every object start through the graph")
        if check.goal_point_distances:  # the points' centre may lie in a wall between them (bins)
            lines.append("  object start centre -> each goal point: "
                         + ", ".join(text.removeprefix("graph ") for text in check.goal_point_texts))
        else:
            lines.append(f"  object start centre -> goal region centre: {check.graph_distance_text} "
                         f"(straight {check.euclidean_distance:.3f} m)")
    weld = scene.physics.gripper_weld
    lines.append(f"reach (horizontal distance from the shoulder axis {fmt(SHOULDER_XY)} / the arm's reach at that "
                 f"height{weld_words(weld)}): gripper start {float(shoulder_distance(scene.gripper_start)):.3f} / "
                 f"{gripper_reach(scene.gripper_start[2], weld):.3f} m; goal nearest the limit "
                 f"{fmt(check.limit_goal)} {check.goal_reach[0]:.3f} / {check.goal_reach[1]:.3f} m")
    lines += [f"note: {note}" for note in check.notes]
    lines.append("ok" if not check.notes else "ok, with the notes above")
    return "\n".join(lines)
