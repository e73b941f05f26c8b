"""experiments/screening.py on a tiny run: a candidate's row beside the committed paper-recipe run of its seed,
read over the same iterations."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from ghgg.analysis.summary import load_run, moving_average
from ghgg.core.curriculum import CurriculumConfig
from ghgg.envs.scenes import SCENES
from ghgg.training.config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]


def screening_config(tiny_config) -> TrainConfig:
    """tests/conftest.py's tiny_config on FetchPickObstacle, seed 1, 3 iterations, on the scene's own lattice."""
    return dataclasses.replace(tiny_config, scene="FetchPickObstacle", iterations=3, seed=1,
                               curriculum=CurriculumConfig(pool_size=4, max_dis_samples=10))


def test_screening_puts_each_run_beside_the_paper_recipes_run_of_its_seed(make_run, tiny_config, tmp_path):
    make_run(Path("screen", "tiny", "FetchPickObstacle-ghgg-s1"), screening_config(tiny_config),
             scene=SCENES["FetchPickObstacle"].replace(max_episode_steps=10))
    done = subprocess.run([sys.executable, str(ROOT / "experiments" / "screening.py"), "--screen",
                           str(tmp_path / "screen"), "--out", str(tmp_path / "out")], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    (row,) = json.loads((tmp_path / "out" / "screening.json").read_text())
    assert (row["scene"], row["candidate"], row["seed"], row["ours"]["iterations"]) == ("FetchPickObstacle", "tiny",
                                                                                       1, 3)
    paper = load_run(ROOT / "results/pick_obstacle/finger_start/runs/FetchPickObstacle-ghgg-s1")
    assert row["paper"]["iterations"] == 3 and row["paper"]["at_40"] is None  # read only as far as the candidate
    smooth = moving_average(np.asarray(paper.test_success[:3], float))
    assert row["paper"]["first_0.5"] == (next((i + 1 for i, v in enumerate(smooth) if v >= 0.5), None))
    assert "| FetchPickObstacle | tiny | 1 | 3 |" in (tmp_path / "out" / "screening.md").read_text()
    assert (tmp_path / "out" / "screening.png").read_bytes()[:4] == b"\x89PNG"
