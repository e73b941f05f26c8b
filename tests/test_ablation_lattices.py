"""experiments/lattice_sizes.py: the authors' ablation lattices have the paper's point counts."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER_POINTS = {("FetchPushLabyrinth", "31x31x11"): 10_571, ("FetchPushLabyrinth", "14x19x5"): 1_330,
                ("FetchPushLabyrinth", "14x19x2"): 532, ("FetchPickObstacle", "31x31x11"): 10_571,
                ("FetchPickObstacle", "11x15x9"): 1_485, ("FetchPickObstacle", "3x10x4"): 120}


def test_lattice_sizes_measures_each_ablation_lattice_with_the_papers_point_count(tmp_path):
    out = tmp_path / "sizes.json"
    done = subprocess.run([sys.executable, str(ROOT / "experiments" / "lattice_sizes.py"), "--repeats", "1",
                           "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows = json.loads(out.read_text())
    assert {(row["scene"], row["shape"]): row["points"] for row in rows} == PAPER_POINTS
    assert all(0 < row["free"] < row["points"] and row["edges"] > row["free"] and row["build_s"] > 0 for row in rows)
    committed = json.loads((ROOT / "results" / "ablations" / "lattice_sizes.json").read_text())
    counts = ("points", "free", "edges")
    assert [{k: r[k] for k in counts} for r in committed] == [{k: r[k] for k in counts} for r in rows]
