"""results/collect.py: runs gathered from several places into one results folder, and nothing collected lost."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from test_run_plots import make_run

COLLECT = Path(__file__).resolve().parent.parent / "results" / "collect.py"


def collect(*args):
    return subprocess.run([sys.executable, str(COLLECT), *map(str, args)], capture_output=True, text=True)


def test_runs_from_a_root_and_a_single_run_directory_are_summarised_together(tmp_path):
    make_run(tmp_path / "a", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    single = make_run(tmp_path / "b", "FetchPushLabyrinth-hgg-s0", [0.0, 0.0, 0.0], method="hgg")
    out = tmp_path / "results"
    done = collect(tmp_path / "a", single, out)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())["scenes"]["FetchPushLabyrinth"]
    assert sorted(summary) == ["ghgg", "hgg"]
    assert (out / "runs" / "FetchPushLabyrinth-hgg-s0" / "progress.csv").is_file()


def test_a_collected_run_of_another_configuration_is_not_replaced(tmp_path):
    make_run(tmp_path / "old", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    out = tmp_path / "results"
    assert collect(tmp_path / "old", out).returncode == 0
    kept = (out / "runs" / "FetchPushLabyrinth-ghgg-s0" / "progress.csv").read_text()
    make_run(tmp_path / "new", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.0, 0.0, 0.0])  # same name, other config

    refused = collect(tmp_path / "new", out)
    assert refused.returncode != 0 and "another configuration" in refused.stderr
    assert (out / "runs" / "FetchPushLabyrinth-ghgg-s0" / "progress.csv").read_text() == kept


def test_two_runs_of_one_name_are_refused_and_named(tmp_path):
    make_run(tmp_path / "a", "FetchPushLabyrinth-ghgg-s0", [0.0, 1.0])
    make_run(tmp_path / "b", "FetchPushLabyrinth-ghgg-s0", [0.0, 1.0])
    make_run(tmp_path / "b", "FetchPushLabyrinth-hgg-s0", [0.0, 0.0], method="hgg")
    refused = collect(tmp_path / "a", tmp_path / "b", tmp_path / "results")
    assert refused.returncode != 0
    assert "ghgg-s0" in refused.stderr and "hgg-s0" not in refused.stderr.replace("ghgg-s0", "")
    assert not (tmp_path / "results").exists()


def test_goal_heights_of_a_pick_scene_are_written_per_iteration_and_kept_after_the_goals_are_gone(tmp_path):
    run = make_run(tmp_path / "runs", "FetchPickNoObstacle-ghgg-s0", [0.0, 0.0], scene="FetchPickNoObstacle",
                   goals=True)
    make_run(tmp_path / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.0], goals=True)
    second = run / "goals" / "000002.npz"
    with np.load(second) as data:
        files = dict(data)
    files["exploration_goals"][:, 2] = 0.425  # the block's resting height
    files["exploration_goals"][: len(files["exploration_goals"]) // 2, 2] = 0.55  # half the goals ask for a lift
    np.savez(second, **files)
    out = tmp_path / "results"
    assert collect(tmp_path / "runs", out).returncode == 0

    def rows():
        with open(out / "goal_heights.csv", newline="") as handle:
            return {(r["run"], int(r["iteration"])): r for r in csv.DictReader(handle)}

    first = rows()
    assert sorted(first) == [("FetchPickNoObstacle-ghgg-s0", 1), ("FetchPickNoObstacle-ghgg-s0", 2)]  # no Labyrinth
    assert float(first["FetchPickNoObstacle-ghgg-s0", 1]["raised"]) == 0.0
    assert float(first["FetchPickNoObstacle-ghgg-s0", 2]["raised"]) == 0.5
    assert float(first["FetchPickNoObstacle-ghgg-s0", 2]["p90"]) == 0.55
    for path in (run / "goals").glob("*.npz"):
        path.unlink()
    assert collect(tmp_path / "runs", out).returncode == 0
    assert rows() == first
