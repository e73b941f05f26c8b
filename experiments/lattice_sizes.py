"""The ablation lattices' point counts and build times (results/ablations/lattice_sizes.json).

    .venv/bin/python experiments/lattice_sizes.py [--repeats 3] [--out results/ablations/lattice_sizes.json]

For each lattice of the paper's appendix ablation (the authors' shapes, results/ablations/README.md) and the default
31x31x11: the lattice points, the free vertices and edges, and the seconds to build the graph and to prepare its
rows for the goal region (what a G-HGG run does once at its start), the median of --repeats builds without cache.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from ghgg.core.graph import ObstacleGraph
from ghgg.envs.scenes import SCENES

LATTICES = {
    "FetchPushLabyrinth": [(31, 31, 11), (14, 19, 5), (14, 19, 2)],
    "FetchPickObstacle": [(31, 31, 11), (11, 15, 9), (3, 10, 4)],
}


def measure(scene_name: str, shape: tuple[int, int, int], repeats: int) -> dict:
    builds, prepares = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        graph = ObstacleGraph(SCENES[scene_name], shape=shape,
                              out_of_field="extend" if scene_name == "FetchPushLabyrinth" else "authors")
        built = time.perf_counter()
        graph.prepare_targets()
        builds.append(built - start)
        prepares.append(time.perf_counter() - built)
    return {"scene": scene_name, "shape": "x".join(map(str, shape)), "points": graph.n_lattice,
            "free": graph.n_free, "edges": int(graph.n_edges), "build_s": round(statistics.median(builds), 4),
            "prepare_targets_s": round(statistics.median(prepares), 4)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default="out/lattice_sizes.json")
    args = parser.parse_args(argv)
    rows = [measure(scene, shape, args.repeats) for scene, shapes in LATTICES.items() for shape in shapes]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1) + "\n")
    for row in rows:
        print(json.dumps(row))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
