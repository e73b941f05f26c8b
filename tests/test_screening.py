"""experiments/screening.py on tiny runs: a candidate's row beside the control's run of its seed, the control's
beside the committed paper-recipe run of its seed, each read over the same iterations."""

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


def test_screening_puts_each_candidate_beside_the_control_and_the_control_beside_the_committed_run(
        make_run, tiny_config, tmp_path):
    scene = SCENES["FetchPickObstacle"].replace(max_episode_steps=10)
    for folder, iterations in (("paper_control", 2), ("tiny", 3), ("alone", 3), ("confirm", 3)):
        config = dataclasses.replace(screening_config(tiny_config), iterations=iterations,
                                     seed=2 if folder == "alone" else 1)
        make_run(Path("screen", folder, f"FetchPickObstacle-ghgg-s{config.seed}"), config, scene=scene)
    done = subprocess.run([sys.executable, str(ROOT / "experiments" / "screening.py"), "--screen",
                           str(tmp_path / "screen"), "--out", str(tmp_path / "out")], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows = {row["candidate"]: row for row in json.loads((tmp_path / "out" / "screening.json").read_text())}
    assert set(rows) == {"paper_control", "tiny", "alone"}  # confirm/ holds the recipe's runs, no candidate's
    control, candidate, alone = rows["paper_control"], rows["tiny"], rows["alone"]
    assert (candidate["scene"], candidate["seed"], candidate["ours"]["iterations"]) == ("FetchPickObstacle", 1, 3)
    # The candidate's reference is the control's run of its seed, as far as that goes (2 of 3 iterations).
    assert candidate["reference"] == "control" and candidate["theirs"] == control["ours"]
    # The control's reference is the committed run of its seed, read only as far as the control.
    assert control["reference"] == "committed" and control["theirs"]["iterations"] == 2
    paper = load_run(ROOT / "results/pick_obstacle/finger_start/runs/FetchPickObstacle-ghgg-s1")
    smooth = moving_average(np.asarray(paper.test_success[:2], float))
    assert control["theirs"]["first_0.5"] == (next((i + 1 for i, v in enumerate(smooth) if v >= 0.5), None))
    assert control["theirs"]["at_40"] is None
    assert control["theirs"]["stopped_at"] is None  # the committed run stopped at 56, past the 2 read
    assert alone["reference"] is None and alone["theirs"] is None  # seed 2 has no control run yet
    table = (tmp_path / "out" / "screening.md").read_text()
    assert "| FetchPickObstacle | tiny | 1 | 3 | control |" in table
    assert "| FetchPickObstacle | alone | 2 | 3 | none yet | – (–) |" in table
    assert (tmp_path / "out" / "screening.png").read_bytes()[:4] == b"\x89PNG"


def test_early_lifts_read_the_saved_pick_diagnostics_of_iterations_11_to_40_only(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))  # as a script's siblings find it
    import screening
    run_dir = tmp_path / "candidate" / "runs" / "FetchPickNoObstacle-ghgg-s0"
    run_dir.mkdir(parents=True)
    assert screening.early_lifts(run_dir, 80) is None  # no diagnostics saved
    lines = [{"iteration": i, "lifted": 1.0 if 11 <= i <= 40 else 0.0} for i in range(1, 81)]
    lines[20]["lifted"] = 0.4  # iteration 21
    (tmp_path / "candidate" / "pick_diagnose_FetchPickNoObstacle-ghgg-s0.jsonl").write_text(
        "".join(json.dumps(line) + "\n" for line in lines))
    assert screening.early_lifts(run_dir, 80) == round((29 + 0.4) / 30, 2)
    assert screening.early_lifts(run_dir, 39) is None  # the run is shorter than the window
