"""Summaries of run directories: smoothing, grouping, first crossings, stop iterations, the paper's numbers."""

import csv
import json

import numpy as np
import pytest

from ghgg.analysis import summary
from ghgg.cli import main
from ghgg.envs.scenes import SCENES, scene_to_dict
from ghgg.runs.rundir import PROGRESS_COLUMNS, RunDirectoryError

# The published table (ghgg-reference.md section 4): first iteration at 0.5 / 0.8 / 0.9 (None: never), final.
PUBLISHED = {
    ("FetchPushLabyrinth", "ghgg"): ((120, 165, 240), 0.96),
    ("FetchPushLabyrinth", "hgg"): ((None, None, None), 0.00),
    ("FetchPushLabyrinth", "her"): ((None, None, None), 0.00),
    ("FetchPickObstacle", "ghgg"): ((63, 90, 118), 0.98),
    ("FetchPickObstacle", "hgg"): ((357, None, None), 0.57),
    ("FetchPickObstacle", "her"): ((None, None, None), 0.00),
    ("FetchPickNoObstacle", "ghgg"): ((84, 91, 102), 0.98),
    ("FetchPickNoObstacle", "hgg"): ((77, 85, 91), 0.96),
    ("FetchPickNoObstacle", "her"): ((None, None, None), 0.00),
    ("FetchPickAndThrow", "ghgg"): ((573, None, None), 0.53),
    ("FetchPickAndThrow", "hgg"): ((None, None, None), 0.29),
    ("FetchPickAndThrow", "her"): ((None, None, None), 0.00),
}


def progress_run(root, name, success, *, method="ghgg", seed=0, stop=0, scene="FetchPushLabyrinth"):
    """A run directory with config.json and a progress.csv whose test_success is `success` (iteration 1 first);
    goals_stopped is `stop` from iteration `stop` on (0: never)."""
    run_dir = root / name
    run_dir.mkdir(parents=True)
    (run_dir / "config.json").write_text(json.dumps({
        "ghgg_version": "0.1.0",
        "config": {"scene": scene, "method": method, "seed": seed, "iterations": 400},
        "scene_definition": scene_to_dict(SCENES[scene])}))
    with open(run_dir / "progress.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(PROGRESS_COLUMNS)
        for iteration, value in enumerate(success, start=1):
            row = dict.fromkeys(PROGRESS_COLUMNS, 0)
            row.update(iteration=iteration, episodes=50 * iteration, env_steps=5000 * iteration, test_success=value,
                       goals_stopped=stop if stop and iteration >= stop else 0)
            writer.writerow([row[c] for c in PROGRESS_COLUMNS])
    return run_dir


def step(at, n, low=0.0, high=1.0):
    """`low` before iteration `at`, `high` from it on, for iterations 1..n."""
    return [high if i >= at else low for i in range(1, n + 1)]


@pytest.fixture
def runs(tmp_path):
    """Three G-HGG seeds whose median over seeds is 0 (it. 1-4), 0.1 (5-6), 1 (7 on); the third seed is shorter
    and created first. Smoothed (centred, 5): 0.44 at 6, 0.64 at 7, 0.82 at 8, 1.0 at 9 -> 7 / 8 / 9.
    The raw median would give 7 / 7 / 7, a trailing average 9 / 10 / 11, the mean (never above 0.7) 7 / - / -."""
    dirs = [
        progress_run(tmp_path, "ghgg-s2", [0.1] * 15, seed=2),
        progress_run(tmp_path, "ghgg-s0", step(5, 15) + [0.6] * 5, seed=0, stop=6),
        progress_run(tmp_path, "ghgg-s1", step(7, 20), seed=1, stop=9),
        progress_run(tmp_path, "hgg-s0", [0.0, 0.2, 0.4, 0.4, 0.4, 0.4], method="hgg", seed=0),
        progress_run(tmp_path, "hgg-s1", [0.0, 0.1, 0.3, 0.45, 0.45, 0.45], method="hgg", seed=1),
        progress_run(tmp_path, "other-scene", step(3, 10), scene="FetchPickObstacle", seed=4),
    ]
    return tmp_path, dirs


def test_moving_average_is_centred_and_cut_at_the_ends():
    values = [0, 0, 0, 1, 1, 1]
    assert summary.moving_average(values, 5) == pytest.approx([0, 1 / 4, 2 / 5, 3 / 5, 3 / 4, 1])
    assert summary.moving_average(values, 3) == pytest.approx([0, 0, 1 / 3, 2 / 3, 1, 1])
    assert summary.moving_average(values, 1) == pytest.approx(values)
    assert summary.moving_average(np.zeros(0), 5).shape == (0,)
    for bad in (0, 4, 2.0):
        with pytest.raises(ValueError, match="odd window"):
            summary.moving_average(values, bad)


def test_first_reaching_counts_equal_as_reached_and_none_for_never():
    iterations = np.array([3, 4, 5, 6])
    assert summary.first_reaching(iterations, [0.1, 0.7999999999999999, 0.9, 1.0], 0.8) == 4
    assert summary.first_reaching(iterations, [0.1, 0.2, 0.3, 0.4], 0.5) is None


def test_summarize_finds_the_constructed_first_iterations(runs):
    root, dirs = runs
    result = summary.summarize(dirs)
    assert result["smoothing"]["kind"] == "centred moving average" and result["smoothing"]["window"] == 5
    assert result["thresholds"] == [0.5, 0.8, 0.9]
    assert list(result["scenes"]) == ["FetchPushLabyrinth", "FetchPickObstacle"]
    assert list(result["scenes"]["FetchPushLabyrinth"]) == ["ghgg", "hgg"]
    ghgg = result["scenes"]["FetchPushLabyrinth"]["ghgg"]
    assert ghgg["first_iteration"] == {"0.5": 7, "0.8": 8, "0.9": 9}
    assert ghgg["seeds"] == [0, 1, 2] and ghgg["runs"] == 3
    assert ghgg["run_dirs"] == [str(root / f"ghgg-s{s}") for s in (0, 1, 2)]
    assert ghgg["iterations_per_seed"] == [20, 20, 15]
    assert ghgg["iterations_completed"] == 15  # the shortest run: seed 0's drop to 0.6 after 15 is not seen
    assert ghgg["final_median"] == 1.0 and ghgg["max_median"] == 1.0
    assert ghgg["final_median_smoothed"] == 1.0
    assert ghgg["stop_iteration"] == [6, 9, 0]
    assert ghgg["iterations_planned"] == [400, 400, 400]
    # each seed alone, over all its iterations: seed 0 steps to 1 at 5 (smoothed 0.6 at 5, 0.8 at 6, 1 at 7)
    # and seed 2 never leaves 0.1
    per_seed = {entry["seed"]: entry for entry in ghgg["per_seed"]}
    assert per_seed[0]["first_iteration"] == {"0.5": 5, "0.8": 6, "0.9": 7} and per_seed[0]["iterations"] == 20
    assert per_seed[0]["final_median"] == pytest.approx(0.6)
    assert per_seed[2]["first_iteration"] == {"0.5": None, "0.8": None, "0.9": None}


def test_summarize_reports_never_and_raw_and_smoothed_final(runs):
    _, dirs = runs
    result = summary.summarize(dirs)
    hgg = result["scenes"]["FetchPushLabyrinth"]["hgg"]
    assert hgg["first_iteration"] == {"0.5": None, "0.8": None, "0.9": None}
    # median over two seeds = their mean: 0, 0.15, 0.35, 0.425, 0.425, 0.425
    assert hgg["final_median"] == pytest.approx(0.425)
    assert hgg["max_median"] == pytest.approx(0.425)
    assert hgg["final_median_smoothed"] == pytest.approx((0.425 * 3) / 3)
    assert hgg["stop_iteration"] == [0, 0]
    other = result["scenes"]["FetchPickObstacle"]["ghgg"]
    # one seed, step at 3; the window is cut at the start: 1/3 (it. 1-3), 1/2 (1-4), 3/5, 4/5, 1 -> 2 / 4 / 5
    assert other["first_iteration"] == {"0.5": 2, "0.8": 4, "0.9": 5} and other["seeds"] == [4]


def test_smoothing_can_be_switched_off(runs):
    _, dirs = runs
    ghgg = summary.summarize(dirs, smooth=1)["scenes"]["FetchPushLabyrinth"]["ghgg"]
    assert ghgg["first_iteration"] == {"0.5": 7, "0.8": 7, "0.9": 7}


def test_paper_comparison_for_the_same_scene_and_method(runs):
    _, dirs = runs
    result = summary.summarize(dirs)
    paper = result["scenes"]["FetchPushLabyrinth"]["ghgg"]["paper"]
    assert paper["runs"] == 5 and paper["iterations"] == 400
    # The same centred 5-iteration smoothing on the paper's median: 120 / 164 / 242 (table: 120 / 165 / 240).
    assert paper["first_iteration"] == {"0.5": 120, "0.8": 164, "0.9": 242}
    for found, published in zip(paper["first_iteration"].values(), (120, 165, 240)):
        assert abs(found - published) <= 10
    assert paper["final_median"] == pytest.approx(0.96, abs=0.005)
    assert paper["median_at_iterations_completed"] == 0.0  # the paper's G-HGG is still at 0 at iteration 15
    assert result["scenes"]["FetchPushLabyrinth"]["hgg"]["paper"]["first_iteration"]["0.5"] is None
    assert result["scenes"]["FetchPickObstacle"]["ghgg"]["paper"]["first_iteration"]["0.5"] == pytest.approx(63, abs=3)


@pytest.mark.parametrize("key", sorted(PUBLISHED))
def test_paper_summary_reproduces_the_published_table(key):
    (firsts, final) = PUBLISHED[key]
    stats = summary.paper_summary()[key[0]][key[1]]
    assert stats["iterations"] == (600 if key[0] == "FetchPickAndThrow" else 400)
    for found, raw, published in zip(stats["first_iteration"].values(), stats["first_iteration_unsmoothed"].values(),
                                     firsts):
        if published is None:
            assert found is None and raw is None
        else:
            assert abs(found - published) <= 3 and abs(raw - published) <= 1
    assert stats["final_median"] == pytest.approx(final, abs=0.006)


def test_paper_curves_are_read_from_the_package():
    curves = summary.paper_curves()
    assert len(curves) == 12
    curve = summary.paper_curve("FetchPickAndThrow", "ghgg")
    assert curve["iteration"].tolist() == list(range(1, 601))
    assert np.all(curve["q25"] <= curve["median"] + 1e-9) and np.all(curve["median"] <= curve["q75"] + 1e-9)
    assert summary.paper_curve("FetchPush", "ghgg") is None


def test_a_scene_the_paper_lacks_has_no_paper_numbers(tmp_path):
    run = progress_run(tmp_path, "push", step(2, 6), scene="FetchPush")
    assert summary.summarize([run])["scenes"]["FetchPush"]["ghgg"]["paper"] is None


def test_a_run_without_iterations_yet(tmp_path):
    run = progress_run(tmp_path, "empty", [])
    group = summary.summarize([run])["scenes"]["FetchPushLabyrinth"]["ghgg"]
    assert group["iterations_completed"] == 0
    assert group["first_iteration"] == {"0.5": None, "0.8": None, "0.9": None}
    assert group["final_median"] is None and group["stop_iteration"] == [0]


def test_curve_groups_give_the_median_and_quartile_arrays(runs):
    _, dirs = runs
    groups = summary.curve_groups(dirs, smooth=1)
    assert list(groups) == [("FetchPushLabyrinth", "ghgg"), ("FetchPushLabyrinth", "hgg"),
                            ("FetchPickObstacle", "ghgg")]
    group = groups["FetchPushLabyrinth", "ghgg"]
    assert group.iterations.tolist() == list(range(1, 16)) and group.truncated
    assert group.success.shape == (3, 15)
    assert group.median.tolist() == [0.0] * 4 + [0.1] * 2 + [1.0] * 9
    assert group.q25 == pytest.approx([0.0] * 4 + [0.05] * 2 + [0.55] * 9)
    assert group.q75 == pytest.approx([0.05] * 4 + [0.55] * 2 + [1.0] * 9)
    smoothed = summary.curve_groups(dirs)["FetchPushLabyrinth", "ghgg"]
    assert smoothed.median == pytest.approx(summary.moving_average(group.median, 5))
    assert smoothed.median_raw.tolist() == group.median.tolist()


def test_find_runs_expands_a_folder_of_runs_and_drops_duplicates(runs, tmp_path):
    root, dirs = runs
    assert summary.find_runs([root]) == sorted(dirs)
    assert summary.find_runs([dirs[0], dirs[0], root]) == [dirs[0]] + [d for d in sorted(dirs) if d != dirs[0]]
    (tmp_path / "nothing").mkdir()
    with pytest.raises(RunDirectoryError, match="no config.json"):
        summary.find_runs([tmp_path / "nothing"])


def test_write_summary_and_the_command_line(runs, tmp_path, capsys):
    root, dirs = runs
    written = summary.write_summary(dirs, tmp_path / "out" / "summary.json")
    assert json.loads((tmp_path / "out" / "summary.json").read_text()) == written
    assert main(["summary", str(root), "--out", str(tmp_path / "cli.json")]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((tmp_path / "cli.json").read_text()) == written
    assert main(["summary", "--paper"]) == 0
    paper = json.loads(capsys.readouterr().out)["paper"]
    assert paper["FetchPickNoObstacle"]["hgg"]["first_iteration"] == {"0.5": 77, "0.8": 85, "0.9": 91}
    assert main(["summary", str(tmp_path / "missing")]) == 2
    assert "no config.json" in capsys.readouterr().err


def test_a_damaged_or_missing_progress_file_is_named(tmp_path, capsys):
    run = progress_run(tmp_path, "run", [0.0, 0.5, 1.0])
    path = run / "progress.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:2]) + lines[2].replace("0.5", "abc", 1) + lines[3])
    with pytest.raises(RunDirectoryError, match=r"progress.csv line 3, column test_success: expected a number, "
                                                r"found 'abc'"):
        summary.load_run(run)
    path.write_text("".join(lines[:2]) + "2,100\n" + lines[3])
    with pytest.raises(RunDirectoryError, match=r"progress.csv line 3: expected 15 comma-separated numbers"):
        summary.load_run(run)
    assert main(["plot", "curves", str(run), "--out", str(tmp_path / "c.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "line 3" in err and "Traceback" not in err
    path.unlink()
    with pytest.raises(RunDirectoryError, match=r"progress.csv is missing"):
        summary.load_run(run)
    assert main(["plot", "curves", str(run), "--out", str(tmp_path / "c.png")]) == 2
    assert f"{path} is missing" in capsys.readouterr().err


def test_a_last_line_still_being_written_is_left_out(tmp_path):
    run = progress_run(tmp_path, "run", [0.0, 0.5, 1.0])
    path = run / "progress.csv"
    path.write_text(path.read_text() + "4,200,20000,0.")  # no line end yet
    assert summary.load_run(run).iterations.tolist() == [1, 2, 3]


def test_the_summary_lists_the_commits_and_machines_that_made_the_runs(tmp_path, capsys):
    first = progress_run(tmp_path, "ghgg-s0", [0.0, 0.5], seed=0)
    (first / "provenance.json").write_text(json.dumps({"commit": "abc1234", "host": "node-7", "cpu": "x86 [avx2]"}))
    second = progress_run(tmp_path, "ghgg-s1", [0.0, 0.5], seed=1)
    (second / "provenance.json").write_text(json.dumps({"commit": "def5678", "dirty": True, "host": "node-7",
                                                        "cpu": "x86 [avx2]"}))
    progress_run(tmp_path, "ghgg-s2", [0.0, 0.5], seed=2)  # an older run: no provenance.json
    progress_run(tmp_path, "hgg-s0", [0.0, 0.0], method="hgg")
    (tmp_path / "hgg-s0" / "provenance.json").write_text(json.dumps({"commit": "abc1234"}))  # no machine recorded
    assert main(["summary", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    ghgg = result["scenes"]["FetchPushLabyrinth"]["ghgg"]
    assert ghgg["seeds"] == [0, 1, 2]
    assert ghgg["commits"] == ["abc1234", "def5678 + uncommitted changes", "not recorded"]
    assert ghgg["machines"] == ["node-7 (x86 [avx2])", "node-7 (x86 [avx2])", "not recorded"]
    made_by = result["made_by"]
    assert made_by["commits"] == {"abc1234": [str(first), str(tmp_path / "hgg-s0")],
                                  "def5678 + uncommitted changes": [str(second)],
                                  "not recorded": [str(tmp_path / "ghgg-s2")]}
    assert list(made_by["machines"]) == ["node-7 (x86 [avx2])", "not recorded"]  # "not recorded" last
    assert made_by["machines"]["not recorded"] == [str(tmp_path / "ghgg-s2"), str(tmp_path / "hgg-s0")]
    assert captured.err.splitlines() == [
        "commits: abc1234: 2 runs; def5678 + uncommitted changes: 1 run; not recorded: 1 run",
        "machines: node-7 (x86 [avx2]): 2 runs; not recorded: 2 runs"]


def test_a_damaged_provenance_file_is_named(tmp_path, capsys):
    run = progress_run(tmp_path, "run", [0.0, 0.5])
    (run / "provenance.json").write_text("{not json")
    assert main(["summary", str(run)]) == 2
    [line] = capsys.readouterr().err.splitlines()
    assert line.startswith("ghgg summary: error: ") and f"{run / 'provenance.json'}: not JSON" in line
