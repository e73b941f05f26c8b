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

Regenerate the pictures in ``docs/``::

    python -m ghgg.plots scenes docs/scenes       # docs/scenes/<Name>.png for every scene, and
                                                  # docs/graph/<Name>.png for the four paper scenes
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle

from ghgg.scenes import PAPER_SCENES, SCENES, TABLE_TOP_Z, Box, Scene

if TYPE_CHECKING:
    from ghgg.graph import ObstacleGraph

__all__ = [
    "COLORS",
    "VIEWS",
    "draw_lattice",
    "draw_path",
    "draw_scene",
    "main",
    "plot_graph",
    "plot_scene",
    "scene_figure",
    "view_limits",
]

VIEWS: dict[str, tuple[int, int]] = {"top": (0, 1), "front": (0, 2), "side": (1, 2)}
"""View name -> (horizontal axis, vertical axis) as indices into (x, y, z)."""

COLORS = {
    "table": "#eadcc0", "table_edge": "#b99c6b",
    "obstacle": "#4a5160", "obstacle_edge": "#2b2f38", "margin": "#4a5160",
    "field": "#555555",
    "start": "#2f6fd0", "start_fill": "#bcd3f5", "goal": "#1f9a4a", "goal_fill": "#bfe6c9",
    "gripper": "#111111",
    "free": "#8a8f99", "removed": "#e08a8a", "path": "#ef6c00",
}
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
    points (with the success threshold as circles in the top view) and the gripper start.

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
    handles: list[Any] = []
    for view in ("top", "front", "side"):
        handles = draw_scene(axes[view], scene, view=view, legend=False, margin=margin)
    axes["legend"].axis("off")
    if title:
        figure.suptitle(title, fontsize=10)
    return figure, axes, handles


def plot_scene(scene: Scene, path: str | os.PathLike) -> Path:
    """Write a PNG of the scene (top, front and side views with a legend); returns the path."""
    figure, axes, handles = scene_figure(scene)
    axes["legend"].legend(handles=handles, loc="upper left", fontsize=7.5, frameon=False,
                          title=_scene_caption(scene), title_fontsize=7.5, alignment="left")
    return _save(figure, path)


def _scene_caption(scene: Scene) -> str:
    return (f"{scene.name}\ngripper {scene.gripper.value}, threshold {scene.distance_threshold * 100:g} cm,\n"
            f"{scene.max_episode_steps} steps, {len(scene.obstacles)} obstacle(s)")


def _save(figure: Figure, path: str | os.PathLike) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=_DPI, facecolor="white")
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
               goal_point_paths: Sequence[np.ndarray] = ()) -> Path:
    """Write the graph picture: scene views, the start layer of the lattice (top view), the shortest path
    from `start` to `goal` in every view, and the graph's numbers beside the legend.

    `goal_point_paths` (for a discrete goal set) are drawn thinner, one per goal point.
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
    caption = (f"{scene.name}\n"
               f"lattice {n_x}×{n_y}×{n_z}: {graph.n_free:,} of {graph.n_lattice:,} points free,\n"
               f"{graph.n_edges:,} edges, margin {graph.margin * 100:g} cm\n"
               f"start → goal centre: graph {graph_distance:.3f} m,\nEuclidean {euclidean:.3f} m")
    axes["legend"].legend(handles=handles, loc="upper left", fontsize=7, frameon=False, title=caption,
                          title_fontsize=7.5, alignment="left")
    return _save(figure, out_png)


# ----------------------------------------------------------------------------------------------------- CLI

def write_scene_pictures(out_dir: str | os.PathLike, graph_dir: str | os.PathLike | None = None,
                         scenes: Sequence[str] | None = None) -> dict[str, Any]:
    """Write ``<out_dir>/<Name>.png`` for every scene and ``<graph_dir>/<Name>.png`` (default: a ``graph``
    folder beside `out_dir`) for the paper scenes among them; returns {name: path} and the graph results."""
    from ghgg.graph import describe_graph

    out_dir = Path(out_dir)
    graph_dir = out_dir.parent / "graph" if graph_dir is None else Path(graph_dir)
    names = list(SCENES) if scenes is None else list(scenes)
    written: dict[str, Any] = {"scenes": {}, "graphs": {}}
    for name in names:
        written["scenes"][name] = str(plot_scene(SCENES[name], out_dir / f"{name}.png"))
        if name in PAPER_SCENES:
            written["graphs"][name] = describe_graph(SCENES[name], graph_dir / f"{name}.png")
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ghgg.plots scenes OUT_DIR [--graph-dir DIR] [--scene NAME ...]``."""
    parser = argparse.ArgumentParser(prog="python -m ghgg.plots", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    scenes = commands.add_parser("scenes", help="scene pictures for every scene, graph pictures for the paper's")
    scenes.add_argument("out_dir", help="folder for <Name>.png scene pictures (e.g. docs/scenes)")
    scenes.add_argument("--graph-dir", default=None, help="folder for graph pictures (default: OUT_DIR/../graph)")
    scenes.add_argument("--scene", action="append", choices=sorted(SCENES), help="only these scenes (repeatable)")
    args = parser.parse_args(argv)
    if args.command == "scenes":
        written = write_scene_pictures(args.out_dir, args.graph_dir, args.scene)
        for path in written["scenes"].values():
            print(path)
        for result in written["graphs"].values():
            print(f"{result['png']}: graph {result['graph_distance']:.3f} m, "
                  f"Euclidean {result['euclidean_distance']:.3f} m, {result['n_free']} / {result['n_lattice']} free")
    return 0


if __name__ == "__main__":
    sys.exit(main())
