"""`ghgg compare groups|schedules`: runs of one setting on one picture, with the numbers read off the curves."""

import json

from ghgg.analysis.compare import groups_figure
from ghgg.cli import main

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def step(at, n, low=0.0, high=1.0):
    """`low` before iteration `at`, `high` from it on, for iterations 1..n."""
    return [high if i >= at else low for i in range(1, n + 1)]


def test_groups_give_each_groups_first_iterations_and_smoothed_median(fake_run, tmp_path, capsys):
    before = [fake_run(tmp_path / "before", f"s{seed}", step(8, 120), seed=seed) for seed in (0, 1, 2)]
    after = [fake_run(tmp_path / "after", f"s{seed}", step(4, 120), seed=seed) for seed in (0, 1)]
    out = tmp_path / "pictures" / "groups.png"
    assert main(["compare", "groups", "--out", str(out), "--group", "before", *map(str, before),
                 "--group", "after", *map(str, after)]) == 0
    captured = capsys.readouterr()
    first, second = json.loads(captured.out)
    # A step from 0 to 1 at iteration 8, smoothed over 5 iterations: 0.4 at 7, 0.6 at 8, 0.8 at 9, 1.0 at 10.
    first_runs = first.pop("runs")
    assert first == {"group": "before", "method": "ghgg", "seeds": [0, 1, 2], "iterations": 120, "first_0.5": 8,
                     "first_0.8": 9, "first_0.9": 10, "at_100": 1.0, "final": 1.0}
    assert first_runs[0] == {"seed": 0, "iterations": 120, "stop_iteration": None, "first_0.5": 8, "first_0.8": 9,
                             "first_0.9": 10}
    assert second["group"] == "after" and second["first_0.5"] == 4 and second["seeds"] == [0, 1]
    assert [run["first_0.5"] for run in second["runs"]] == [4, 4]
    assert out.read_bytes()[:8] == PNG_SIGNATURE and captured.err.splitlines() == [f"wrote {out}"]


def test_groups_of_different_scenes_or_mixed_methods_are_refused(fake_run, tmp_path, capsys):
    labyrinth = fake_run(tmp_path, "labyrinth", [0.0] * 5)
    obstacle = fake_run(tmp_path, "obstacle", [0.0] * 5, scene="FetchPickObstacle")
    assert main(["compare", "groups", "--out", str(tmp_path / "g.png"), "--group", "a", str(labyrinth),
                 "--group", "b", str(obstacle)]) == 2
    assert "every run must be of one scene, found FetchPickObstacle, FetchPushLabyrinth" in capsys.readouterr().err
    her = fake_run(tmp_path, "her", [0.0] * 5, method="her")
    assert main(["compare", "groups", "--out", str(tmp_path / "g.png"), "--group", "a", str(labyrinth), str(her)]) == 2
    assert "a group's runs must share one method, found ghgg, her" in capsys.readouterr().err
    assert main(["compare", "groups", "--out", str(tmp_path / "g.png"), "--group", "a"]) == 2
    assert "--group 'a': give its run directories after the label" in capsys.readouterr().err
    assert not (tmp_path / "g.png").exists()


def test_groups_of_different_methods_share_a_picture_each_with_its_paper_curve(fake_run, tmp_path, capsys):
    hgg = fake_run(tmp_path, "hgg", step(6, 30), method="hgg", scene="FetchPickObstacle")
    ghgg = [fake_run(tmp_path, f"ghgg-s{seed}", step(3, 30), seed=seed, scene="FetchPickObstacle") for seed in (0, 1)]
    ldhgg = fake_run(tmp_path, "ldhgg", step(12, 30), method="ldhgg", scene="FetchPickObstacle", stop=7)
    figure, _ = groups_figure([("HGG", [hgg]), ("G-HGG", ghgg), ("LD-HGG", [ldhgg])])
    labels = [line.get_label() for line in figure.axes[0].get_lines()]
    # Each method's paper curve where the paper has one (none for LD-HGG, which is ghgg's).
    assert labels == ["HGG (median of 1)", "G-HGG (median of 2)", "LD-HGG (median of 1)",
                      "paper HGG (median of 5)", "paper G-HGG (median of 5)"]
    out = tmp_path / "methods.png"
    assert main(["compare", "groups", "--out", str(out), "--group", "HGG", str(hgg), "--group", "G-HGG",
                 *map(str, ghgg), "--group", "LD-HGG", str(ldhgg)]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(row["method"], row["first_0.5"]) for row in rows] == [("hgg", 6), ("ghgg", 2), ("ldhgg", 12)]
    assert rows[2]["runs"] == [{"seed": 0, "iterations": 30, "stop_iteration": 7, "first_0.5": 12,
                                "first_0.8": 13, "first_0.9": 14}]
    assert out.read_bytes()[:8] == PNG_SIGNATURE


def test_schedules_give_each_runs_numbers_and_rollout_batch(fake_run, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runs = [fake_run(tmp_path, "fast", step(3, 10), seed=0), fake_run(tmp_path, "slow", step(6, 10), seed=1)]
    assert main(["compare", "schedules", *map(str, runs)]) == 0
    captured = capsys.readouterr()
    fast, slow = json.loads(captured.out)
    # Raw, it first succeeds at 3; smoothed, iteration 2 averages 1-4 (the window cut at the start): 0.5.
    assert fast == {"run": "fast", "seed": 0, "rollout_batch": 50, "iterations": 10, "stop_iteration": None,
                    "first_0.05": 3, "first_0.5": 2, "first_0.8": 4, "first_0.9": 5}
    assert slow["first_0.05"] == 6 and slow["seed"] == 1
    assert captured.err.splitlines() == ["wrote out/compare_schedules.png"]
    assert (tmp_path / "out" / "compare_schedules.png").read_bytes()[:8] == PNG_SIGNATURE
