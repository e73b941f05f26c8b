"""LD-HGG's learned distance beside G-HGG's graph distance, from a run's saved snapshots (``ghgg plot distance``).

An LD-HGG run keeps its learned distance at some iterations (``distance/NNNNNN.npz``, `ghgg.runs.recorder`). For
each, the distance from the object start centre to every point of a plane of the field through it (the top
view at the start's height by default, or the side or front view) is drawn over the scene, after the obstacle
graph's distance from the same point in the first panel, on one colour scale: where the learned distance has
learned a wall, its contours bend round it as the graph's do.
`agreement` puts a number on it: the rank correlation of the two over the layer's points the graph reaches. The
straight line's own agreement with the graph (HGG's Euclidean distance, the "straight" map) is the bar: where a
wall bends few of the layer's paths it is near 1 already, and a learned map has learned the wall only where it
agrees better than that.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from scipy.stats import spearmanr

from ghgg.analysis.plots import VIEWS, draw_scene, save_figure, view_limits
from ghgg.core.curriculum import Method
from ghgg.core.graph import ObstacleGraph
from ghgg.core.learned_distance import LearnedDistance
from ghgg.envs.scenes import Scene
from ghgg.runs.checkpoint import read_arrays
from ghgg.runs.rundir import RunDirectoryError, load_run_config, saved_iterations
from ghgg.training.config import TrainConfig

__all__ = ["agreement", "distance_figure", "distance_maps", "distance_snapshots", "load_distance", "plane_maps",
           "plot_distance"]

GRID_POINTS = 121
"""Points per axis of the field's x-y grid the distances are evaluated on."""
PANELS = 4
"""Snapshots drawn by default: evenly spread over the run, its last included."""


def distance_snapshots(run_dir: str | os.PathLike) -> list[int]:
    """The iterations whose learned distance the run kept (sorted).

    Raises:
        RunDirectoryError: the run is no LD-HGG run, or has kept none yet.
    """
    config, _ = load_run_config(Path(run_dir))
    if config.method is not Method.LDHGG:
        raise RunDirectoryError(f"{run_dir}: a {config.method.value} run has no learned distance; `ghgg plot "
                                "distance` draws the runs of --method ldhgg")
    found = saved_iterations(Path(run_dir), "distance")
    if not found:
        raise RunDirectoryError(f"{run_dir}: no learned distance saved yet (distance/NNNNNN.npz, from the first "
                                "iteration that fits it, the 2nd)")
    return found


def load_distance(run_dir: str | os.PathLike, iteration: int, config: TrainConfig | None = None) -> LearnedDistance:
    """The learned distance of one saved iteration, rebuilt with the run's settings."""
    if config is None:
        config, _ = load_run_config(Path(run_dir))
    distance = LearnedDistance(config.curriculum.learned_distance, seed=0)
    path = Path(run_dir) / "distance" / f"{iteration:06d}.npz"
    try:
        distance.load_state_dict(read_arrays(path))
    except (KeyError, ValueError) as error:
        raise RunDirectoryError(f"{path}: not a learned distance of this run's settings ({error})") from None
    return distance


def _grid(scene: Scene, start: np.ndarray, view: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The field's plane of `view` through `start`: (horizontal values, vertical values, points [v, h, 3])."""
    h, v = VIEWS[view]
    low, high = scene.field.low, scene.field.high
    hs, vs = np.linspace(low[h], high[h], GRID_POINTS), np.linspace(low[v], high[v], GRID_POINTS)
    gh, gv = np.meshgrid(hs, vs)  # [v, h], as pcolormesh takes it
    points = np.broadcast_to(start, gh.shape + (3,)).copy()
    points[..., h], points[..., v] = gh, gv
    return hs, vs, points


def distance_maps(run_dir: str | os.PathLike, iterations: list[int] | None = None, view: str = "top"
                  ) -> dict[str, Any]:
    """The learned distances (and the graph's) from the object start centre over the field's plane of `view`
    through it: "top" at the start's height, "side" (y, z) or "front" (x, z) through the start.

    Returns:
        {"scene", "start", "view", "xs", "ys" (the plane's horizontal and vertical values), "learned":
        {iteration: [ny, nx]}, "graph": [ny, nx] (inf: unreachable, nan: inside an obstacle), "straight":
        [ny, nx] (the Euclidean distance), "agreement": {iteration: each learned map's `agreement` with the
        graph}, "straight_agreement": the straight line's, "iterations"}.
    """
    config, scene = load_run_config(Path(run_dir))
    available = distance_snapshots(run_dir)
    if iterations is None:
        picks = np.linspace(0, len(available) - 1, min(PANELS, len(available)))
        iterations = [available[int(round(i))] for i in picks]
    missing = [i for i in iterations if i not in available]
    if missing:
        raise ValueError(f"--iterations: {missing} not saved; {run_dir} has the learned distance of iterations "
                         f"{available}")
    maps = plane_maps(scene, config, {i: load_distance(run_dir, i, config) for i in iterations}, view)
    return {**maps, "iterations": list(iterations)}


def plane_maps(scene: Scene, config: TrainConfig, distances: dict[Any, LearnedDistance], view: str = "top"
               ) -> dict[str, Any]:
    """`distance_maps` for any learned distances, keyed as given (iterations, or labels of where each learned)."""
    if view not in VIEWS:
        raise ValueError(f"--view: expected one of {sorted(VIEWS)}, found {view!r}")
    start = np.asarray(scene.object_start.center, float)
    xs, ys, points = _grid(scene, start, view)
    learned = {key: distance.distance(points, start[None])[..., 0] for key, distance in distances.items()}
    curriculum = config.curriculum
    graph = ObstacleGraph(scene, shape=curriculum.graph_shape or scene.graph_shape, margin=curriculum.graph_margin,
                          neighbourhood=curriculum.graph_neighbourhood, out_of_field="extend")
    graph_map = graph.distance(points, start[None])[..., 0].astype(float)
    inside = np.zeros(points.shape[:2], bool)
    for obstacle in scene.obstacles:
        inside |= obstacle.contains(points.reshape(-1, 3)).reshape(inside.shape)
    graph_map[inside] = np.nan
    straight = np.linalg.norm(points - start, axis=-1)
    return {"scene": scene, "start": start, "view": view, "xs": xs, "ys": ys, "learned": learned,
            "graph": graph_map, "straight": straight,
            "agreement": {key: agreement(m, graph_map) for key, m in learned.items()},
            "straight_agreement": agreement(straight, graph_map)}


def agreement(learned: np.ndarray, graph: np.ndarray) -> float:
    """Spearman's rank correlation of a learned map with the graph's over the points the graph reaches: 1 when
    the learned distance orders the points as the graph does (walls included), lower when it cuts through them."""
    reached = np.isfinite(graph)
    return float(spearmanr(learned[reached], graph[reached]).statistic)


def distance_figure(maps: dict[str, Any], *, title: str | None = None) -> Figure:
    """The graph's panel first (what each learned map is read against), then one per learned map, in the maps'
    view, on one colour scale (metres); one row for up to five panels. A learned map keyed by an iteration is
    titled "learned, iteration N", one keyed by a string by that string."""
    scene, start = maps["scene"], maps["start"]
    panels = [(f"G-HGG's graph (the straight line's ρ = {maps['straight_agreement']:.2f})", maps["graph"])] + [
        (f"{key if isinstance(key, str) else f'learned, iteration {key}'} (ρ = {maps['agreement'][key]:.2f} with "
         "the graph)", m)
        for key, m in maps["learned"].items()]
    finite = maps["graph"][np.isfinite(maps["graph"])]
    norm = Normalize(0.0, float(np.percentile(finite, 99)) if finite.size else 1.0)
    view = maps["view"]
    (x0, x1), (y0, y1) = view_limits(scene, view)
    columns = min(5, len(panels))
    rows = -(-len(panels) // columns)
    width = 3.3 * columns
    figure = Figure(figsize=(width, rows * 3.3 * (y1 - y0) / (x1 - x0) + 1.0), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for ax, (label, values) in zip(axes.flat, panels):
        draw_scene(ax, scene, view=view, legend=False, title=label)
        ax.pcolormesh(maps["xs"], maps["ys"], np.ma.masked_invalid(values), cmap="viridis", norm=norm,
                      shading="nearest", alpha=0.85, zorder=0.5)
        ax.contour(maps["xs"], maps["ys"], np.ma.masked_invalid(values), levels=np.arange(0.1, norm.vmax, 0.1),
                   colors="white", linewidths=0.5, zorder=0.6)
        ax.plot(*start[list(VIEWS[view])], marker="*", color="#d62728", markersize=9, zorder=11)
        ax.title.set_fontsize(7)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    figure.colorbar(ScalarMappable(norm, "viridis"), ax=axes, shrink=0.8,
                    label=f"distance from the object start ★ (m)\nin the plane {_plane(view, start)}")
    figure.suptitle(title or f"{scene.name}: LD-HGG's learned distance and G-HGG's graph", fontsize=9)
    return figure


def _plane(view: str, start: np.ndarray) -> str:
    """The coordinate a view's plane holds fixed, in words: "z = 0.425 m"."""
    fixed = ({0, 1, 2} - set(VIEWS[view])).pop()
    return f"{'xyz'[fixed]} = {start[fixed]:.3f} m"


def plot_distance(run_dir: str | os.PathLike, out_png: str | os.PathLike, *,
                  iterations: list[int] | None = None, view: str = "top") -> dict[str, Any]:
    """Write the picture of `distance_figure` for a run; returns {"png", "iterations", "agreement" (per
    iteration), "straight_line_agreement"}."""
    maps = distance_maps(run_dir, iterations, view)
    path = save_figure(distance_figure(maps, title=f"{Path(run_dir).name}: learned distance and the graph's"),
                       out_png)
    return {"png": str(path), "iterations": maps["iterations"],
            "agreement": {i: round(rho, 4) for i, rho in maps["agreement"].items()},
            "straight_line_agreement": round(maps["straight_agreement"], 4)}
