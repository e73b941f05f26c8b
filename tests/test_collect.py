"""results/collect.py: runs gathered from several places into one results folder, and nothing collected lost."""

import json
import subprocess
import sys
from pathlib import Path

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
