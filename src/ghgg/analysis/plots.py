"""Pictures: scenes (top, front and side views), the obstacle graph and its shortest paths.

Every function draws on a matplotlib ``Axes`` it is given, or builds a ``matplotlib.figure.Figure`` directly
(Agg canvas, no pyplot, so importing this module changes no global backend and is safe in threads and on
headless machines). Units are metres in the world frame.

Views: ``"top"`` (x right, y up), ``"front"`` (x right, z up) and ``"side"`` (y right, z up), all with equal
aspect. :func:`scene_figure` lays the three out as a third-angle drawing with the legend in the free corner::

    +-----------+---------+
    | top (x,y) | legend  |
    +-----------+---------+
    | front(x,z)| side(y,z)|
    +-----------+---------+

Run pictures: :func:`plot_goals` (a run's exploration goals over the top view, coloured by iteration, as in
the paper's hindsight-goal figures) and :func:`plot_curves` (test success against iteration, median over seeds
with the 25-75 % band, the paper's curves dashed); the numbers behind them are in :mod:`ghgg.analysis.summary`.

The command line is ``ghgg plot``::

    ghgg plot scene --out docs/scenes --graph-dir docs/graph   # docs/: every scene, the paper scenes' graphs
    ghgg plot goals RUN_DIR [--out PNG] [--every N]             # default out/goals/<run>.png
    ghgg plot curves RUN_DIR... [--out PNG] [--no-paper] [--smooth N]   # default out/curves.png
"""

from __future__ import annotations

import math
import os
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize, to_hex, to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle
from matplotlib.patheffects import withStroke

from ghgg.analysis.summary import SMOOTH_WINDOW, curve_groups, load_run, paper_curve, split_setting
from ghgg.core.curriculum import Method
from ghgg.core.graph import AUTHORS_FAR, ObstacleGraph
from ghgg.envs.scenes import PAPER_SCENES, SHOULDER_XY, TABLE_TOP_Z, Box, Scene, gripper_reach, weld_words
from ghgg.runs.checkpoint import read_arrays
from ghgg.runs.rundir import load_run_config

__all__ = [
    "COLORS",
    "METHOD_COLORS",
    "METHOD_LABELS",
    "VIEWS",
    "curves_figure",
    "describe_graph",
    "draw_lattice",
    "draw_path",
    "draw_scene",
    "goals_data",
    "goals_figure",
    "plot_curves",
    "plot_goals",
    "plot_graph",
    "plot_scene",
    "save_figure",
    "scene_figure",
    "view_limits",
    "write_scene_pictures",
]

VIEWS: dict[str, tuple[int, int]] = {"top": (0, 1), "front": (0, 2), "side": (1, 2)}
"""View name -> (horizontal axis, vertical axis) as indices into (x, y, z)."""

COLORS = {
    "table": "#eadcc0", "table_edge": "#b99c6b",
    "obstacle": "#4a5160", "obstacle_edge": "#2b2f38", "margin": "#4a5160",
    "field": "#555555",
    "start": "#2f6fd0", "start_fill": "#bcd3f5", "goal": "#1f9a4a", "goal_fill": "#bfe6c9",
    "gripper": "#111111", "reach": "#b03a2e",
    "free": "#8a8f99", "removed": "#e08a8a", "path": "#ef6c00",
}
METHOD_COLORS = {"ghgg": "#1f6fc5", "hgg": "#e8740c", "her": "#2e9e44", "ldhgg": "#8e44ad"}
"""Fixed colour of each method in the curve plots (any other method: grey)."""
METHOD_LABELS = {"ghgg": "G-HGG", "hgg": "HGG", "her": "HER", "ldhgg": "LD-HGG"}
_LABELS = "xyz"
_DPI = 150


# ------------------------------------------------------------------------------------------------ helpers

def _rect(box: Box, view: str, *, grow: float = 0.0, **style: Any) -> Rectangle:
    h, v = VIEWS[view]
    low, size = box.low - grow, 2 * (np.asarray(box.half_size, float) + grow)
    return Rectangle((low[h], low[v]), size[h], size[v], **style)


def _region(ax: Axes, box: Box, view: str, color: str, fill: str, zorder: float, hatch: str | None = None) -> None:
    """A distribution's box: filled where it has extent, a thick line (or dot) where it is flat."""
    h, v = VIEWS[view]
    half = np.asarray(box.half_size, float)
    if half[h] > 0 and half[v] > 0:
        ax.add_patch(_rect(box, view, facecolor=fill, alpha=0.75 if view == "top" else 0.5, edgecolor=color,
                           linewidth=1.4, zorder=zorder, hatch=hatch))
    else:
        low, high = box.low, box.high
        # Flat: a thick line; a hatched (start) region thinner, so a goal line under it still shows.
        ax.plot([low[h], high[h]], [low[v], high[v]], color=color, linewidth=4.5 if hatch is None else 2.2,
                alpha=0.75,
                solid_capstyle="butt", zorder=zorder)


def _circle_crosses_box(center: Sequence[float], radius: float, low: Sequence[float], high: Sequence[float]) -> bool:
    """Whether a circle's line passes through an axis-aligned rectangle (part of it inside, part outside)."""
    c, lo, hi = np.asarray(center, float), np.asarray(low, float), np.asarray(high, float)
    nearest = np.linalg.norm(np.clip(c, lo, hi) - c)
    farthest = np.linalg.norm(np.maximum(np.abs(c - lo), np.abs(c - hi)))
    return nearest < radius < farthest


def view_limits(scene: Scene, view: str, pad: float = 0.03) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits that show the tables, field, obstacles, regions and gripper start of a scene in a view.

    Elevations (front, side) start just below the table top: the tables are drawn as slabs.
    """
    boxes = [*scene.tables, scene.field, *scene.obstacles, scene.object_start, scene.goal.region()]
    low = np.min([b.low for b in boxes] + [np.asarray(scene.gripper_start)], axis=0) - pad
    high = np.max([b.high for b in boxes] + [np.asarray(scene.gripper_start)], axis=0) + pad
    low[2] = TABLE_TOP_Z - 0.06
    h, v = VIEWS[view]
    return (float(low[h]), float(high[h])), (float(low[v]), float(high[v]))


# --------------------------------------------------------------------------------------------- scene views

def draw_scene(ax: Axes, scene: Scene, *, view: str = "top", legend: bool = True,
               margin: float | None = None, title: str | None = None) -> list[Any]:
    """Draw a scene on `ax`: tables, obstacles, the graph field (dashed), object start region, goal region or
    points (with the success threshold as circles in the top view) and the gripper start; in the top view also
    the arm's reach at the block's resting height (`ghgg.envs.scenes.gripper_reach`, the scene's weld) where it
    crosses the view.

    Args:
        view: "top" (x right, y up; default), "front" (x, z) or "side" (y, z); equal aspect.
        legend: put a legend to the right of the axes (off when the caller places the handles itself).
        margin: also outline the obstacles grown by this many metres (the graph's removal margin).
        title: axes title; default: the scene name for the top view, the view's axes otherwise.

    Returns:
        The legend handles (for a legend placed elsewhere).
    """
    if view not in VIEWS:
        raise ValueError(f"view: expected one of {sorted(VIEWS)}, found {view!r}")
    h, v = VIEWS[view]
    top = view == "top"
    # Elevations are projections: walls are translucent so that what lies behind them (regions, paths) shows.
    region_z = 1 if top else 5
    for table in scene.tables:
        ax.add_patch(_rect(table, view, facecolor=COLORS["table"], edgecolor=COLORS["table_edge"],
                           linewidth=1.0, zorder=0))
    ax.add_patch(_rect(scene.field, view, fill=False, edgecolor=COLORS["field"], linestyle=(0, (5, 3)),
                       linewidth=1.1, zorder=1))
    for obstacle in scene.obstacles:
        ax.add_patch(_rect(obstacle, view, facecolor=COLORS["obstacle"], edgecolor=COLORS["obstacle_edge"],
                           linewidth=0.8, alpha=0.9 if top else 0.45, zorder=4))
        if margin and top:
            ax.add_patch(_rect(obstacle, view, grow=margin, fill=False, edgecolor=COLORS["margin"],
                               linestyle=(0, (2, 2)), linewidth=0.7, alpha=0.8, zorder=4))
    goal = scene.goal
    if goal.box is not None:
        _region(ax, goal.box, view, COLORS["goal"], COLORS["goal_fill"], zorder=region_z)
        if not top and goal.air_probability < 1.0 and goal.box.half_size[2] > 0:
            # Part of the goals lie on the table (FetchPickAndPlace): show that slice too.
            floor = Box((*goal.box.center[:2], float(goal.box.low[2])), (*goal.box.half_size[:2], 0.0))
            _region(ax, floor, view, COLORS["goal"], COLORS["goal_fill"], zorder=region_z)
    else:
        points = np.asarray(goal.points, float)
        if top:
            for point in points:
                ax.add_patch(Circle((point[h], point[v]), scene.distance_threshold, facecolor=COLORS["goal"],
                                    alpha=0.15, edgecolor=COLORS["goal"], linewidth=0.8, zorder=3))
        ax.scatter(points[:, h], points[:, v], marker="*", s=70, color=COLORS["goal"], edgecolors="white",
                   linewidths=0.4, zorder=6)
    # Hatched, on top of the goal: the start region stays visible where the two coincide (FetchPush).
    _region(ax, scene.object_start, view, COLORS["start"], "none", zorder=region_z + 0.5, hatch="////")
    gripper = np.asarray(scene.gripper_start, float)
    ax.scatter([gripper[h]], [gripper[v]], marker="v", s=55, color=COLORS["gripper"], edgecolors="white",
               linewidths=0.6, zorder=7)

    (x0, x1), (y0, y1) = view_limits(scene, view)
    reach = gripper_reach(TABLE_TOP_Z + scene.object_half_size, scene.physics.gripper_weld)
    show_reach = top and _circle_crosses_box(SHOULDER_XY, reach, (x0, y0), (x1, y1))
    if show_reach:  # above everything, also the goals that goals_figure scatters over the scene (zorder 8-10)
        ax.add_patch(Circle(SHOULDER_XY, reach, fill=False, edgecolor=COLORS["reach"], linestyle=(0, (2, 1.5)),
                            linewidth=1.4, zorder=11, path_effects=[withStroke(linewidth=3.2, foreground="white")]))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{_LABELS[h]} (m)")
    ax.set_ylabel(f"{_LABELS[v]} (m)")
    ax.tick_params(labelsize=7)
    ax.xaxis.label.set_size(8)
    ax.yaxis.label.set_size(8)
    names = {"top": "top view", "front": "front view (x, z)", "side": "side view (y, z)"}
    ax.set_title(title if title is not None else (scene.name if view == "top" else names[view]), fontsize=9)

    handles: list[Any] = [Patch(facecolor=COLORS["table"], edgecolor=COLORS["table_edge"], label="table")]
    if scene.obstacles:
        handles.append(Patch(facecolor=COLORS["obstacle"], edgecolor=COLORS["obstacle_edge"], label="obstacle"))
    if margin and scene.obstacles:
        handles.append(Patch(fill=False, edgecolor=COLORS["margin"], linestyle=(0, (2, 2)),
                             label=f"obstacle + {margin * 100:g} cm margin"))
    handles += [
        Patch(fill=False, edgecolor=COLORS["field"], linestyle=(0, (5, 3)), label="graph field"),
        Patch(facecolor="none", edgecolor=COLORS["start"], hatch="////", label="object start region"),
    ]
    if goal.box is not None:
        handles.append(Patch(facecolor=COLORS["goal_fill"], edgecolor=COLORS["goal"], label="goal region"))
    else:
        handles.append(Line2D([], [], marker="*", color=COLORS["goal"], linestyle="none", markersize=9,
                              label=f"goal points (circle: {scene.distance_threshold * 100:g} cm threshold)"))
    handles.append(Line2D([], [], marker="v", color=COLORS["gripper"], linestyle="none", markersize=7,
                          label="gripper start"))
    if show_reach:
        handles.append(Line2D([], [], color=COLORS["reach"], linestyle=(0, (2, 1.5)), linewidth=1.4,
                              label=f"arm's reach at the table{weld_words(scene.physics.gripper_weld)}"))
    if legend:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, frameon=False)
    return handles


def scene_figure(scene: Scene, *, width: float = 8.0, margin: float | None = None,
                 title: str | None = None) -> tuple[Figure, dict[str, Axes], list[Any]]:
    """A figure with the top, front and side views of a scene and a legend axes (see the module docstring).

    Returns:
        (figure, {"top", "front", "side", "legend": Axes}, legend handles). Draw more on the view axes, then
        call ``axes["legend"].legend(handles=...)`` (or use the handles as they are) and save the figure.
    """
    (x0, x1), (y0, y1) = view_limits(scene, "top")
    (_, _), (z0, z1) = view_limits(scene, "front")
    widths, heights = [x1 - x0, y1 - y0], [y1 - y0, z1 - z0]
    # Inches: the panels share one metres-per-inch scale; 1.6 in of labels and gaps in each direction.
    scale = (width - 1.6) / sum(widths)
    figure = Figure(figsize=(width, scale * sum(heights) + 1.6 + (0.35 if title else 0.0)), dpi=_DPI,
                    layout="constrained")
    grid = figure.add_gridspec(2, 2, width_ratios=widths, height_ratios=heights)
    axes = {"top": figure.add_subplot(grid[0, 0]), "legend": figure.add_subplot(grid[0, 1]),
            "front": figure.add_subplot(grid[1, 0]), "side": figure.add_subplot(grid[1, 1])}
    # The top view's handles: every view's, and the arm's reach where it shows.
    handles = draw_scene(axes["top"], scene, view="top", legend=False, margin=margin)
    for view in ("front", "side"):
        draw_scene(axes[view], scene, view=view, legend=False, margin=margin)
    axes["legend"].axis("off")
    if title:
        figure.suptitle(title, fontsize=10)
    return figure, axes, handles


def plot_scene(scene: Scene, path: str | os.PathLike) -> Path:
    """Write a PNG of the scene (top, front and side views with a legend); returns the path."""
    figure, axes, handles = scene_figure(scene)
    axes["legend"].legend(handles=handles, loc="upper left", fontsize=7.5, frameon=False,
                          title=_scene_caption(scene), title_fontsize=7.5, alignment="left")
    return save_figure(figure, path)


def _scene_caption(scene: Scene) -> str:
    return (f"{scene.name}\ngripper {scene.gripper.value}, threshold {scene.distance_threshold * 100:g} cm,\n"
            f"{scene.max_episode_steps} steps, {len(scene.obstacles)} obstacle(s)")


def save_figure(figure: Figure, path: str | os.PathLike, *, dpi: int = _DPI) -> Path:
    """Write `figure` to `path` (its folder made if needed) on a white background; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi, facecolor="white")
    return path


# ---------------------------------------------------------------------------------------------- the graph

def draw_lattice(ax: Axes, graph: ObstacleGraph, *, z: float, max_per_axis: int = 36,
                 removed: bool = True) -> list[Any]:
    """Top view of one lattice layer (the one nearest height `z`): free points as grey dots, removed ones
    (inside an obstacle grown by the margin) as pale red dots; thinned to at most `max_per_axis` per axis.

    Returns legend handles.
    """
    layer = int(np.clip(np.rint((z - graph.low[2]) / graph.spacing[2]), 0, graph.shape[2] - 1))
    step = [max(1, math.ceil(graph.shape[a] / max_per_axis)) for a in (0, 1)]
    positions = graph.lattice_positions[::step[0], ::step[1], layer]        # [nx', ny', 3]
    blocked = graph.blocked[::step[0], ::step[1], layer]
    free = positions[~blocked]
    ax.scatter(free[:, 0], free[:, 1], s=2.5, color=COLORS["free"], linewidths=0, zorder=2)
    thinned = "" if step == [1, 1] else (f", every {_ordinal(step[0])}" if step[0] == step[1]
                                         else f", every {_ordinal(step[0])} in x, {_ordinal(step[1])} in y")
    label = f"free lattice point (z = {positions[0, 0, 2]:.3f} m{thinned})"
    handles = [Line2D([], [], marker="o", color=COLORS["free"], linestyle="none", markersize=3, label=label)]
    if removed and blocked.any():
        gone = positions[blocked]
        ax.scatter(gone[:, 0], gone[:, 1], s=2.5, color=COLORS["removed"], linewidths=0, zorder=5)
        handles.append(Line2D([], [], marker="o", color=COLORS["removed"], linestyle="none", markersize=3,
                              label="removed lattice point"))
    return handles


def _ordinal(n: int) -> str:
    return {2: "2nd", 3: "3rd"}.get(n, f"{n}th")


def draw_path(ax: Axes, path: np.ndarray, *, view: str = "top", color: str = COLORS["path"],
              label: str | None = "shortest path", linewidth: float = 2.2, **style: Any) -> list[Any]:
    """Draw a polyline path [k, 3] (metres) projected on a view; returns legend handles."""
    h, v = VIEWS[view]
    path = np.asarray(path, float)
    ax.plot(path[:, h], path[:, v], color=color, linewidth=linewidth, solid_capstyle="round",
            solid_joinstyle="round", zorder=8, **style)
    return [Line2D([], [], color=color, linewidth=linewidth, label=label)] if label else []


def plot_graph(graph: ObstacleGraph, path: np.ndarray, out_png: str | os.PathLike, *,
               start: np.ndarray, goal: np.ndarray, graph_distance: float,
               goal_point_paths: Sequence[np.ndarray] = (), goal_point_distances: Sequence[float] = ()) -> Path:
    """Write the graph picture: scene views, the start layer of the lattice (top view), the shortest path
    from `start` to `goal` in every view, and the graph's numbers beside the legend.

    `goal_point_paths` (for a discrete goal set) are drawn thinner, one per goal point; `goal_point_distances`
    (their graph distances) go into the caption as a range. A distance that is no length (the authors' 9999 for
    a goal centre inside a wall) is captioned in words (`ObstacleGraph.distance_text`).
    """
    scene = graph.scene
    figure, axes, handles = scene_figure(scene, margin=graph.margin)
    handles = handles + draw_lattice(axes["top"], graph, z=float(start[2]))
    for view in ("top", "front", "side"):
        h, v = VIEWS[view]
        for other in goal_point_paths:
            draw_path(axes[view], other, view=view, color=COLORS["path"], linewidth=1.0, alpha=0.55, label=None)
        draw_path(axes[view], path, view=view)
        # Dotted: from the true start and goal to the lattice vertices they round (or snap) to.
        for point, vertex in ((start, path[0]), (goal, path[-1])):
            axes[view].plot([point[h], vertex[h]], [point[v], vertex[v]], color=COLORS["path"], linewidth=1.0,
                            linestyle=(0, (1, 1.5)), zorder=8)
        axes[view].scatter([start[h]], [start[v]], s=40, marker="o", color=COLORS["start"], edgecolors="white",
                           linewidths=0.8, zorder=9)
        axes[view].scatter([goal[h]], [goal[v]], s=60, marker="X", color=COLORS["goal"], edgecolors="white",
                           linewidths=0.8, zorder=9)
    handles += [
        Line2D([], [], color=COLORS["path"], linewidth=2.2, label="shortest graph path, start → goal centre"),
        Line2D([], [], marker="o", color=COLORS["start"], linestyle="none", markersize=6,
               label="start centre"),
        Line2D([], [], marker="X", color=COLORS["goal"], linestyle="none", markersize=7, label="goal centre"),
    ]
    if len(goal_point_paths):
        handles.insert(-2, Line2D([], [], color=COLORS["path"], linewidth=1.0, alpha=0.55,
                                  label="shortest paths to the goal points"))
    euclidean = float(np.linalg.norm(np.asarray(goal) - np.asarray(start)))
    n_x, n_y, n_z = graph.shape
    distance = graph.distance_text(start, goal, graph_distance, names=_CENTRES)
    distance = textwrap.fill(f"start → goal centre: {distance},", width=44, subsequent_indent="  ")
    caption = (f"{scene.name}\n"
               f"lattice {n_x}×{n_y}×{n_z}: {graph.n_free:,} of {graph.n_lattice:,} points free,\n"
               f"{graph.n_edges:,} edges, margin {graph.margin * 100:g} cm\n"
               f"{distance}\nEuclidean {euclidean:.3f} m")
    finite = [d for d in goal_point_distances if math.isfinite(d) and d < AUTHORS_FAR]
    if finite:
        caption += f"\nstart → goal points: graph {min(finite):.3f}–{max(finite):.3f} m"
    axes["legend"].legend(handles=handles, loc="upper left", fontsize=7, frameon=False, title=caption,
                          title_fontsize=7.5, alignment="left")
    return save_figure(figure, out_png)


_CENTRES = ("object start centre", "goal centre")  # what describe_graph measures between


def describe_graph(scene: Scene, out_png: str | os.PathLike, **graph_kwargs: Any) -> dict[str, Any]:
    """Build the scene's graph, measure the start -> goal distance and draw it (for ``ghgg graph``).

    Writes `out_png`: a top view with the obstacles, the free lattice points of the start's layer (thinned)
    and the shortest path from the object start centre to the goal region centre, plus front and side views.
    Prints nothing.

    Returns:
        :meth:`ObstacleGraph.stats` plus ``start``, ``goal``, ``graph_distance`` and ``euclidean_distance``
        (metres), ``graph_distance_text`` (the distance in words: a length, or why there is none, e.g. the
        authors' 9999 for a goal centre inside a wall), ``path_vertices``, ``png`` and, for a discrete goal set,
        ``goal_point_graph_distances`` (one per goal point; their paths are drawn too, since the set's centre may
        be no goal at all).
    """
    graph = ObstacleGraph(scene, **graph_kwargs)
    start = np.asarray(scene.object_start.center, float)
    goal = np.asarray(scene.goal.region().center, float)
    graph_distance = float(graph.distance(start, goal[None])[0])
    path = graph.shortest_path(start, goal)
    result: dict[str, Any] = {}
    goal_point_paths = []
    if scene.goal.box is None:  # a discrete set: its centre may be no goal at all (FetchPickAndThrow: a wall)
        points = np.asarray(scene.goal.points, float)
        goal_point_paths = [graph.shortest_path(start, point) for point in points]
        result["goal_point_graph_distances"] = [float(d) for d in graph.distance(start, points)]
    plot_graph(graph, path, out_png, start=start, goal=goal, graph_distance=graph_distance,
               goal_point_paths=goal_point_paths, goal_point_distances=result.get("goal_point_graph_distances", ()))
    return {
        **graph.stats(),
        "start": [float(v) for v in start],
        "goal": [float(v) for v in goal],
        "graph_distance": graph_distance,
        "graph_distance_text": graph.distance_text(start, goal, graph_distance, names=_CENTRES),
        "euclidean_distance": float(np.linalg.norm(goal - start)),
        "path_vertices": int(len(path)),
        **result,
        "png": str(out_png),
    }


# ------------------------------------------------------------------------------------------ run pictures

def _method_label(setting: str) -> str:
    """G-HGG, or "G-HGG, plus" for a `setting_key` of another recipe."""
    method, preset = split_setting(setting)
    label = METHOD_LABELS.get(method, method)
    return label if preset == "paper" else f"{label}, {preset}"


def _method_color(setting: str) -> str:
    """The method's colour; another recipe's runs in a darker shade of it."""
    method, preset = split_setting(setting)
    color = METHOD_COLORS.get(method, "#777777")
    return color if preset == "paper" else to_hex(_shade(color, 0.45))


def _shade(color: str, amount: float) -> tuple[float, float, float]:
    """`color` mixed with black (amount > 0) or white (amount < 0)."""
    rgb = np.asarray(to_rgb(color))
    return tuple(rgb * (1 - amount) if amount >= 0 else rgb + (1 - rgb) * -amount)


def goals_data(run_dir: str | os.PathLike, *, every: int = 1) -> dict[str, Any]:
    """The goals of a run directory (``goals/NNNNNN.npz``) for :func:`plot_goals`.

    Iterations 1, 1 + every, 1 + 2 every, ... are read, and always the last one and the stop iteration.

    Returns:
        {"scene": Scene, "method": Method, "seed", "iterations": [n] read, "last_iteration",
        "stop_iteration": iteration at which the stop condition fired (0: never; from progress.csv's
        goals_stopped, else the first goals file with ``stopped`` set; HER has none),
        "exploration_goals" [N, 3] and "exploration_iteration" [N] of the iterations up to the stop (all when it
        never fired; after it the exploration goals are the target goals), "target_goals" [M, 3] of every
        iteration read}.

    Raises:
        FileNotFoundError: the run has no goals files yet.
    """
    if not isinstance(every, int) or every < 1:
        raise ValueError(f"every: expected an integer >= 1, found {every!r}")
    run_dir = Path(run_dir)
    config, scene = load_run_config(run_dir)
    files = {int(p.stem): p for p in (run_dir / "goals").glob("*.npz") if p.stem.isdigit()}
    if not files:
        raise FileNotFoundError(f"{run_dir / 'goals'} holds no NNNNNN.npz goals files (has the run started?)")
    data = {it: read_arrays(files[it]) for it in sorted(files)}
    last = max(files)
    stop = 0
    if config.method is not Method.HER:
        if (run_dir / "progress.csv").is_file():
            stop = load_run(run_dir).stop_iteration
        if not stop:
            stop = next((it for it, d in data.items() if bool(d["stopped"])), 0)
    keep = sorted(it for it in data if (it - 1) % every == 0 or it in (last, stop))
    generated = [it for it in keep if not stop or it <= stop]
    exploration = [np.asarray(data[it]["exploration_goals"], float).reshape(-1, 3) for it in generated]
    return {
        "scene": scene, "method": config.method, "seed": config.seed, "iterations": np.asarray(keep),
        "last_iteration": last, "stop_iteration": stop,
        "exploration_goals": np.concatenate(exploration) if exploration else np.zeros((0, 3)),
        "exploration_iteration": np.concatenate([np.full(len(g), it) for it, g in zip(generated, exploration)])
        if exploration else np.zeros(0, int),
        "target_goals": np.concatenate([np.asarray(data[it]["target_goals"], float).reshape(-1, 3) for it in keep]),
    }


def goals_figure(run_dir: str | os.PathLike, *, every: int = 1, view: str = "top",
                 width: float = 6.4) -> Figure:
    """The figure of :func:`plot_goals` (see there)."""
    goals = goals_data(run_dir, every=every)
    scene, method, stop, last = goals["scene"], goals["method"], goals["stop_iteration"], goals["last_iteration"]
    h, v = VIEWS[view]
    (x0, x1), (y0, y1) = view_limits(scene, view)
    plot_width = width - 1.7  # inches left for the colour bar and the labels; title and legend add 2 in
    figure = Figure(figsize=(width, plot_width * (y1 - y0) / (x1 - x0) + 2.0), dpi=_DPI, layout="constrained")
    ax = figure.add_subplot()
    handles = draw_scene(ax, scene, view=view, legend=False, title="")

    targets = goals["target_goals"]
    ax.scatter(targets[:, h], targets[:, v], s=3, color="#6b6b6b", alpha=0.12, linewidths=0, zorder=8,
               rasterized=True)
    points, when = goals["exploration_goals"], goals["exploration_iteration"]
    top = max(int(when.max()) if len(when) else 1, 2)
    norm = Normalize(vmin=1, vmax=top)
    ax.scatter(points[:, h], points[:, v], c=when, cmap="viridis", norm=norm, s=5, alpha=0.85, linewidths=0,
               zorder=9, rasterized=True)
    for obstacle in scene.obstacles:  # outlined above the goals, so that walls buried in goals stay visible
        ax.add_patch(_rect(obstacle, view, fill=False, edgecolor=COLORS["obstacle_edge"], linewidth=1.0,
                           zorder=10))
    colorbar = figure.colorbar(ScalarMappable(norm=norm, cmap="viridis"), ax=ax, fraction=0.05, pad=0.03)
    colorbar.set_label("iteration", fontsize=8)
    colorbar.ax.tick_params(labelsize=7)

    thinned = "" if every == 1 else f", every {_ordinal(every)} iteration"
    handles = [
        Line2D([], [], marker="o", linestyle="none", markersize=4, markerfacecolor="#21918c", markeredgewidth=0,
               label=f"exploration goal (colour: iteration{thinned})"),
        Line2D([], [], marker="o", linestyle="none", markersize=4, markerfacecolor="#6b6b6b", alpha=0.4,
               markeredgewidth=0, label="target goal"),
        *handles,
    ]
    figure.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=7, frameon=False)

    if method is Method.HER:
        note = f"HER: the exploration goals are the target goals; iterations 1–{last}"
    elif stop:
        note = (f"stop condition fired at iteration {stop}"
                + (f"; {stop + 1}–{last}: plain HER on the target goals" if last > stop else ""))
    else:
        note = f"iterations 1–{last}; the stop condition has not fired"
    figure.suptitle(f"{scene.name} · {_method_label(method.value)} · seed {goals['seed']} — exploration goals\n{note}",
                    fontsize=9)
    return figure


def plot_goals(run_dir: str | os.PathLike, out_png: str | os.PathLike, *, every: int = 1, view: str = "top") -> Path:
    """Write the hindsight-goal picture of a run: the scene seen from `view` ("top", "front": x-z, "side": y-z)
    with the exploration goals of every `every`-th iteration as dots coloured by iteration (colour bar), the
    target goals as faint grey dots, and the stop condition in the title. Iterations after the stop (exploration
    goals = target goals, plain HER) are not coloured; a HER run's exploration goals are its target goals.
    Returns the path."""
    return save_figure(goals_figure(run_dir, every=every, view=view), out_png)


def curves_figure(run_dirs: Sequence[str | os.PathLike], *, paper: bool = True,
                  smooth: int | None = None) -> Figure:
    """The figure of :func:`plot_curves` (see there)."""
    smooth = SMOOTH_WINDOW if smooth is None else smooth
    groups = curve_groups(run_dirs, smooth=smooth)
    if not groups:
        raise ValueError("plot_curves: no run directories given")
    scenes = list(dict.fromkeys(scene for scene, _ in groups))
    columns = min(len(scenes), 2)
    rows = math.ceil(len(scenes) / columns)
    figure = Figure(figsize=(5.6 * columns, 3.7 * rows + 0.5), dpi=_DPI, layout="constrained")
    axes = np.atleast_1d(figure.subplots(rows, columns, squeeze=False).ravel())
    paper_drawn = False
    for ax in axes[len(scenes):]:
        ax.axis("off")
    for ax, scene in zip(axes, scenes):
        right = 1
        for (group_scene, method), group in groups.items():
            if group_scene != scene:
                continue
            color = _method_color(method)
            n = len(group.runs)
            label = f"{_method_label(method)}, {n} seed{'s' if n != 1 else ''}"
            if group.truncated:
                label += f" (to it. {group.completed}, the shortest run)"
            if group.completed == 0:
                label += " (no iterations yet)"
            it = group.iterations
            ax.fill_between(it, group.q25, group.q75, color=color, alpha=0.2, linewidth=0, zorder=2)
            ax.plot(it, group.median, color=color, linewidth=1.8, label=label, zorder=4)
            right = max(right, group.completed, max(group.lengths))
        if paper:
            methods = dict.fromkeys(split_setting(m)[0] for (group_scene, m) in groups if group_scene == scene)
            for method in methods:  # the paper's curve once per method, whatever recipes ours ran
                curve = paper_curve(scene, method)
                if curve is None:
                    continue
                paper_drawn = True
                shown = curve["iteration"] <= right
                it = curve["iteration"][shown]
                dark = _shade(_method_color(method), 0.25)
                ax.fill_between(it, curve["q25"][shown], curve["q75"][shown], color=dark, alpha=0.07, linewidth=0,
                                zorder=1)
                for edge in ("q25", "q75"):
                    ax.plot(it, curve[edge][shown], color=dark, linewidth=0.6, alpha=0.55, linestyle=(0, (2, 2)),
                            zorder=1)
                ax.plot(it, curve["median"][shown], color=dark, linewidth=1.3, linestyle=(0, (5, 2.5)),
                        label=f"{_method_label(method)}, paper ({int(curve['runs'].max())} runs)", zorder=3)
        ax.set_xlim(0, right)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3, linewidth=0.6)
        ax.set_title(scene, fontsize=10)
        ax.set_xlabel("iteration", fontsize=8)
        ax.set_ylabel("test success rate", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(loc="upper left", fontsize=7, frameon=True, framealpha=0.85)
    smoothing = f"centred moving average over {smooth} iterations" if smooth > 1 else "not smoothed"
    lines = [f"solid: median over seeds and 25–75 % band, {smoothing}"]
    if paper_drawn:
        lines.append("dashed: Bing et al. 2021 (G-HGG paper), median and 25–75 % (thin dashes) as published")
    elif paper:
        lines.append("the paper has no curve for these scenes and methods")
    if any(g.truncated for g in groups.values()):
        lines.append("runs of one method with different lengths are cut to the iterations all of them completed")
    figure.suptitle("\n".join(lines), fontsize=8, color="#333333")
    return figure


def plot_curves(run_dirs: Sequence[str | os.PathLike], out_png: str | os.PathLike, *, paper: bool = True,
                smooth: int | None = None) -> Path:
    """Write the learning curves of runs: test success against iteration, runs grouped by (scene, method) from
    their config.json, one panel per scene.

    Per method (fixed colours, `METHOD_COLORS`): the median over seeds and the 25–75 % band over the iterations
    every run of the group completed (runs of different lengths are cut to the shortest, said in the legend),
    smoothed by a centred moving average over `smooth` iterations (default
    :data:`ghgg.analysis.summary.SMOOTH_WINDOW` = 5; 1: none). With `paper`, the paper's median (dashed, a darker shade of
    the method's colour) and 25–75 % band (light, thin dashed edges) of the same scene and method, as published
    (already lightly smoothed), up to the longest run's length. A run directory may also be a folder of runs.
    Returns the path.
    """
    return save_figure(curves_figure(run_dirs, paper=paper, smooth=smooth), out_png)


# --------------------------------------------------------------------------------------------- many scenes

def write_scene_pictures(scenes: Sequence[Scene], out_dir: str | os.PathLike,
                         graph_dir: str | os.PathLike | None = None) -> dict[str, Any]:
    """Write ``<out_dir>/<Name>.png`` for every scene and, with `graph_dir`, ``<graph_dir>/<Name>.png`` (as
    :func:`describe_graph`) for the paper scenes among them (``ghgg plot scene``).

    Returns:
        {"scenes": {name: path}, "graphs": {name: describe_graph's result}}.
    """
    written: dict[str, Any] = {"scenes": {}, "graphs": {}}
    for scene in scenes:
        written["scenes"][scene.name] = str(plot_scene(scene, Path(out_dir) / f"{scene.name}.png"))
        if graph_dir is not None and scene.name in PAPER_SCENES:
            written["graphs"][scene.name] = describe_graph(scene, Path(graph_dir) / f"{scene.name}.png")
    return written
