"""`ghgg collect`: runs gathered from several places into one results folder, and nothing collected lost."""

import csv
import json
import shutil

import numpy as np

from ghgg.cli import main


def collect(*args):
    return main(["collect", *map(str, args)])


def test_runs_from_a_root_and_a_single_run_directory_are_summarised_together(fake_run, tmp_path, capsys):
    fake_run(tmp_path / "a", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    single = fake_run(tmp_path / "b", "FetchPushLabyrinth-hgg-s0", [0.0, 0.0, 0.0], method="hgg")
    out = tmp_path / "results"
    assert collect(tmp_path / "a", single, out) == 0
    summary = json.loads((out / "summary.json").read_text())["scenes"]["FetchPushLabyrinth"]
    assert sorted(summary) == ["ghgg", "hgg"]
    assert (out / "runs" / "FetchPushLabyrinth-hgg-s0" / "progress.csv").is_file()
    wrote = capsys.readouterr().err.splitlines()
    assert f"wrote {out / 'runs' / 'FetchPushLabyrinth-hgg-s0'}" in wrote
    assert f"wrote {out / 'curves.png'}" in wrote and f"wrote {out / 'summary.json'}" in wrote


def test_a_run_short_of_its_iterations_is_collected_and_named_as_unfinished(fake_run, tmp_path, capsys):
    done = fake_run(tmp_path / "a", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    going = fake_run(tmp_path / "a", "FetchPushLabyrinth-ghgg-s1", [0.0, 0.0], seed=1)
    config = json.loads((going / "config.json").read_text())
    config["config"]["iterations"] = 300
    (going / "config.json").write_text(json.dumps(config))
    assert collect(tmp_path / "a", tmp_path / "results") == 0
    assert (tmp_path / "results" / "runs" / going.name / "progress.csv").is_file()
    err = capsys.readouterr().err
    assert f"note: {going} has 2 of its 300 iterations; collect it again when it has finished" in err
    assert f"note: {done}" not in err


def test_a_runs_provenance_is_kept_beside_its_progress_and_an_older_run_without_one_is_collected_as_it_is(
        fake_run, tmp_path):
    new = fake_run(tmp_path / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5])
    (new / "provenance.json").write_text('{"commit": "abc1234", "host": "node-7"}\n')
    fake_run(tmp_path / "runs", "FetchPushLabyrinth-ghgg-s1", [0.0, 0.5], seed=1)
    out = tmp_path / "results"
    assert collect(tmp_path / "runs", out) == 0
    assert (out / "runs" / "FetchPushLabyrinth-ghgg-s0" / "provenance.json").read_text() == \
        '{"commit": "abc1234", "host": "node-7"}\n'
    assert sorted(p.name for p in (out / "runs" / "FetchPushLabyrinth-ghgg-s1").iterdir()) == \
        ["config.json", "progress.csv"]


def test_a_collected_run_of_another_configuration_is_not_replaced(fake_run, tmp_path, capsys):
    fake_run(tmp_path / "old", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    out = tmp_path / "results"
    assert collect(tmp_path / "old", out) == 0
    kept = (out / "runs" / "FetchPushLabyrinth-ghgg-s0" / "progress.csv").read_text()
    fake_run(tmp_path / "new", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.0, 0.0, 0.0])  # same name, other config
    capsys.readouterr()

    assert collect(tmp_path / "new", out) == 2
    [line] = capsys.readouterr().err.splitlines()
    assert line.startswith("ghgg collect: error: ") and "another configuration" in line
    assert (out / "runs" / "FetchPushLabyrinth-ghgg-s0" / "progress.csv").read_text() == kept


def test_a_run_extended_since_it_was_collected_replaces_its_copy(fake_run, tmp_path, capsys):
    run_dir = fake_run(tmp_path / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    out = tmp_path / "results"
    assert collect(tmp_path / "runs", out) == 0
    shutil.rmtree(run_dir)
    fake_run(tmp_path / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0, 1.0, 1.0])  # the same run, 2 more

    assert collect(tmp_path / "runs", out) == 0
    copy = out / "runs" / "FetchPushLabyrinth-ghgg-s0"
    assert json.loads((copy / "config.json").read_text())["config"]["iterations"] == 5
    assert len((copy / "progress.csv").read_text().splitlines()) == 1 + 5


def test_two_runs_of_one_name_are_refused_and_named(fake_run, tmp_path, capsys):
    fake_run(tmp_path / "a", "FetchPushLabyrinth-ghgg-s0", [0.0, 1.0])
    fake_run(tmp_path / "b", "FetchPushLabyrinth-ghgg-s0", [0.0, 1.0])
    fake_run(tmp_path / "b", "FetchPushLabyrinth-hgg-s0", [0.0, 0.0], method="hgg")
    assert collect(tmp_path / "a", tmp_path / "b", tmp_path / "results") == 2
    err = capsys.readouterr().err
    assert "ghgg-s0" in err and "hgg-s0" not in err.replace("ghgg-s0", "")
    assert not (tmp_path / "results").exists()


def test_goals_names_a_run_that_is_not_there(fake_run, tmp_path, capsys):
    fake_run(tmp_path / "a", "FetchPushLabyrinth-ghgg-s0", [0.0, 1.0])
    assert collect(tmp_path / "a", tmp_path / "results", "--goals", "FetchPushLabyrinth-ghgg-s9") == 2
    assert "--goals names no run under" in capsys.readouterr().err
    assert not (tmp_path / "results").exists()


def test_goal_heights_of_a_pick_scene_are_written_per_iteration_and_kept_after_the_goals_are_gone(fake_run, tmp_path):
    run = fake_run(tmp_path / "runs", "FetchPickNoObstacle-ghgg-s0", [0.0, 0.0], scene="FetchPickNoObstacle",
                   goals=True)
    fake_run(tmp_path / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.0], goals=True)
    second = run / "goals" / "000002.npz"
    with np.load(second) as data:
        files = dict(data)
    files["exploration_goals"][:, 2] = 0.425  # the block's resting height
    files["exploration_goals"][: len(files["exploration_goals"]) // 2, 2] = 0.55  # half the goals ask for a lift
    np.savez(second, **files)
    out = tmp_path / "results"
    assert collect(tmp_path / "runs", out, "--goals", "FetchPickNoObstacle-ghgg-s0") == 0
    assert (out / "goals_FetchPickNoObstacle-ghgg-s0.png").is_file()
    assert (out / "goals_FetchPickNoObstacle-ghgg-s0_side.png").is_file()  # a free gripper: heights matter

    def rows():
        with open(out / "goal_heights.csv", newline="") as handle:
            return {(r["run"], int(r["iteration"])): r for r in csv.DictReader(handle)}

    first = rows()
    assert sorted(first) == [("FetchPickNoObstacle-ghgg-s0", 1), ("FetchPickNoObstacle-ghgg-s0", 2)]  # no Labyrinth
    assert float(first["FetchPickNoObstacle-ghgg-s0", 1]["raised"]) == 0.0
    assert float(first["FetchPickNoObstacle-ghgg-s0", 2]["raised"]) == 0.5
    assert float(first["FetchPickNoObstacle-ghgg-s0", 2]["p90"]) == 0.55
    with open(out / "goal_regions.csv", newline="") as handle:  # the Labyrinth run's goals, per iteration
        assert [r["iteration"] for r in csv.DictReader(handle)] == ["1", "2"]
    for path in (run / "goals").glob("*.npz"):
        path.unlink()
    assert collect(tmp_path / "runs", out) == 0
    assert rows() == first
