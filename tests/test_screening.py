"""experiments/screening.py on a tiny run: a candidate's row beside the committed paper-recipe run of its seed,
read over the same iterations."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from ghgg.analysis.summary import load_run, moving_average
from ghgg.core.agent import AgentConfig
from ghgg.core.curriculum import CurriculumConfig
from ghgg.core.replay import ReplayConfig
from ghgg.envs.scenes import SCENES
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]


def test_screening_puts_each_run_beside_the_paper_recipes_run_of_its_seed(tmp_path):
    config = TrainConfig(
        scene="FetchPickObstacle", method="ghgg", iterations=3, seed=1, episodes_per_iteration=2, rollout_batch=2,
        updates_per_episode=2, target_update_every=2, warmup_steps=20, eval_episodes=1,
        normalizer_samples_per_episode=8, agent=AgentConfig(hidden_size=8, hidden_layers=1, batch_size=4),
        replay=ReplayConfig(capacity_episodes=3), curriculum=CurriculumConfig(pool_size=4, max_dis_samples=10))
    run_dir = tmp_path / "screen" / "tiny" / "FetchPickObstacle-ghgg-s1"
    run = TrainingRun.create(config, run_dir, scene=SCENES["FetchPickObstacle"].replace(max_episode_steps=10))
    run.run(progress=False)
    run.close()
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
