"""Graph distance: the authors' dense all-pairs table vs rows from the targets only. Prints ONE JSON object.

For FetchPushLabyrinth (31 x 31 x 11) and FetchPickAndThrow (51 x 51 x 7):

- ``allpairs_s`` / ``allpairs_peak_mib``: the authors' approach -- build the graph, then Dijkstra from every
  vertex into a dense float64 [V, V] table;
- ``ours_s`` / ``ours_peak_mib``: build the graph + ``prepare_targets()`` for the scene's goal distribution;
- ``speedup`` = allpairs_s / ours_s, ``memory_ratio`` = allpairs_peak_mib / ours_peak_mib;
- ``cost_matrix_ms``: ``distance(trajectories [1000, 101, 3], targets [50, 3]).min(axis=1)`` (HGG's cost matrix
  before the value term), median of 20 after 3 warm-up calls; trajectory points uniform in the field (many
  fall inside obstacles and need the snapping term: the harder case), targets from the goal distribution.

And ``fine_grid``: FetchPushLabyrinth at 1 cm spacing, built + prepared + one cost matrix query.

Each measurement runs in a fresh subprocess; peak memory is that process's peak RSS (``ru_maxrss``) minus its
RSS after the imports, so it counts what the measured code allocated (numpy, scipy and C heaps alike).
Goals: speedup >= 10 and memory_ratio >= 10 on both scenes, cost_matrix_ms <= 50, fine grid <= 10 s, <= 2 GiB.

    python benchmarks/graph.py [--scene NAME ...] [--skip-allpairs]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

SCENE_NAMES = ("FetchPushLabyrinth", "FetchPickAndThrow")


def _rss_mib() -> float:
    with open("/proc/self/statm") as file:
        return int(file.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def _peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB


def child(task: str, scene_name: str) -> dict:
    """One measurement, in this (fresh) process."""
    import numpy as np
    import scipy.sparse.csgraph

    from ghgg.core.graph import ObstacleGraph
    from ghgg.envs.scenes import SCENES

    scene = SCENES[scene_name]
    baseline = _rss_mib()
    if task == "allpairs":
        start = time.perf_counter()
        graph = ObstacleGraph(scene)
        table = scipy.sparse.csgraph.dijkstra(graph.csgraph, directed=True)   # [V, V] float64
        seconds = time.perf_counter() - start
        assert table.shape == (graph.n_free, graph.n_free) and table.dtype == np.float64
        return {"seconds": seconds, "peak_mib": _peak_mib() - baseline, "n_free": graph.n_free,
                "table_mib": table.nbytes / 2 ** 20}
    if task == "ours":
        start = time.perf_counter()
        graph = ObstacleGraph(scene)
        rows = graph.prepare_targets()
        seconds = time.perf_counter() - start
        peak = _peak_mib() - baseline
        rng = np.random.default_rng(0)
        trajectories = scene.field.sample(rng, 1000 * 101).reshape(1000, 101, 3)
        targets = scene.goal.sample(rng, 50)
        for _ in range(3):
            graph.distance(trajectories, targets).min(axis=1)
        times = []
        for _ in range(20):
            tic = time.perf_counter()
            cost = graph.distance(trajectories, targets).min(axis=1)                 # [1000, 50]
            times.append(time.perf_counter() - tic)
        assert cost.shape == (1000, 50)
        return {"seconds": seconds, "peak_mib": peak, "rows": rows, "n_free": graph.n_free,
                "rows_mib": graph.stats()["cached_rows_mib"], "cost_matrix_ms": 1e3 * float(np.median(times)),
                "cost_matrix_ms_min": 1e3 * float(np.min(times))}
    if task == "fine":
        rng = np.random.default_rng(0)
        trajectories = scene.field.sample(rng, 1000 * 101).reshape(1000, 101, 3)
        targets = scene.goal.sample(rng, 50)
        baseline = _rss_mib()
        start = time.perf_counter()
        graph = ObstacleGraph(scene, spacing=0.01)
        rows = graph.prepare_targets()
        cost = graph.distance(trajectories, targets).min(axis=1)
        seconds = time.perf_counter() - start
        start_centre = np.asarray(scene.object_start.center)
        goal_centre = np.asarray(scene.goal.region().center)
        assert np.isfinite(cost).all()
        return {"seconds": seconds, "peak_mib": _peak_mib() - baseline, "points": graph.n_lattice,
                "n_free": graph.n_free, "shape": list(graph.shape), "rows": rows,
                "start_goal_distance": float(graph.distance(start_centre, goal_centre[None])[0])}
    raise ValueError(f"unknown task {task!r}")


def run_child(task: str, scene_name: str) -> dict:
    output = subprocess.run([sys.executable, __file__, "--child", task, scene_name], check=True,
                            capture_output=True, text=True).stdout
    return json.loads(output)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--child", nargs=2, metavar=("TASK", "SCENE"), help=argparse.SUPPRESS)
    parser.add_argument("--scene", action="append", choices=SCENE_NAMES, help="only these scenes")
    parser.add_argument("--skip-allpairs", action="store_true", help="skip the (slow, 2 GB) all-pairs baseline")
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(*args.child)))
        return

    result: dict = {"machine": {"cpus": os.cpu_count(), "load_before": list(os.getloadavg())}}
    for name in args.scene or SCENE_NAMES:
        ours = run_child("ours", name)
        entry = {"n_free": ours["n_free"], "rows": ours["rows"], "rows_mib": round(ours["rows_mib"], 2),
                 "ours_s": round(ours["seconds"], 4), "ours_peak_mib": round(ours["peak_mib"], 1),
                 "cost_matrix_ms": round(ours["cost_matrix_ms"], 2),
                 "cost_matrix_ms_min": round(ours["cost_matrix_ms_min"], 2)}
        if not args.skip_allpairs:
            authors = run_child("allpairs", name)
            entry |= {"allpairs_s": round(authors["seconds"], 2), "allpairs_peak_mib": round(authors["peak_mib"], 1),
                      "allpairs_table_mib": round(authors["table_mib"], 1),
                      "speedup": round(authors["seconds"] / ours["seconds"], 1),
                      "memory_ratio": round(authors["peak_mib"] / max(ours["peak_mib"], 1e-3), 1)}
        result[name] = entry
    fine = run_child("fine", "FetchPushLabyrinth")
    result["fine_grid"] = {"fine_grid_s": round(fine["seconds"], 3), "fine_grid_peak_mib": round(fine["peak_mib"], 1),
                           "fine_grid_points": fine["points"], "fine_grid_free": fine["n_free"],
                           "fine_grid_shape": fine["shape"], "fine_grid_rows": fine["rows"],
                           "fine_grid_start_goal_m": round(fine["start_goal_distance"], 4)}
    scenes = [result[n] for n in (args.scene or SCENE_NAMES)]
    result["goals_met"] = {
        "speedup_ge_10": None if args.skip_allpairs else all(e["speedup"] >= 10 for e in scenes),
        "memory_ratio_ge_10": None if args.skip_allpairs else all(e["memory_ratio"] >= 10 for e in scenes),
        "cost_matrix_le_50ms": all(e["cost_matrix_ms"] <= 50 for e in scenes),
        "fine_grid_le_10s_2gib": fine["seconds"] <= 10 and fine["peak_mib"] <= 2048,
    }
    result["machine"]["load_after"] = list(os.getloadavg())
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
