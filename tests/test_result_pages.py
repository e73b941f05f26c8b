"""experiments/result_pages.py on hand-written runs: each page's numbers, its verdicts (the ablations' orderings and
third seeds, the goals of LD-HGG and the improved recipe), and its tables written between the README's markers."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "experiments"))
import result_pages  # noqa: E402  (a script, imported as its siblings import each other)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def step(at: int, n: int) -> list[float]:
    """0 before iteration `at`, 1 from it on; smoothed over 5 iterations it reaches 0.8 at at + 1, 0.9 at at + 2."""
    return [1.0 if i >= at else 0.0 for i in range(1, n + 1)]


def runs(fake_run, folder: Path, scene: str, method: str, curves: dict[int, list[float]], stop: int = 0,
         preset: str = "paper", close: list[float] | None = None) -> None:
    for seed, success in curves.items():
        fake_run(folder, f"{scene}-{method}-s{seed}", success, scene=scene, method=method, seed=seed, stop=stop,
                 preset=preset, close=close)


def with_markers(page: Path, folder: str) -> None:
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(f"# Page\n\nbefore\n<!-- {folder} tables: experiments/result_pages.py -->\nold table\n"
                    f"<!-- end of {folder} tables -->\nafter\n")


def test_the_ablation_page_orders_settings_over_common_seeds_and_asks_third_seeds_of_each_settings_own(
        fake_run, tmp_path):
    results, scene = tmp_path / "results", "FetchPushLabyrinth"
    # The reference: over its three seeds the median reaches 0.8 at 101, over seeds 0-1 (the settings') at 150.
    runs(fake_run, results / "labyrinth/runs", scene, "ghgg", {0: step(100, 300), 1: step(150, 300),
                                                                2: step(60, 300)}, stop=80)
    runs(fake_run, results / "ablations/stop_0.6/runs", scene, "ghgg", {0: step(110, 300), 1: step(170, 300)})
    runs(fake_run, results / "ablations/stop_0.9/runs", scene, "ghgg", {0: step(120, 300), 1: step(120, 300)})
    # The never-stopping runs' close fraction passes 0.6 at 71 and never 0.9.
    runs(fake_run, results / "plus/confirm/runs", scene, "ghgg", {0: step(200, 300), 1: [0.0] * 300,
                                                                  2: step(100, 300)}, close=[0.5] * 70 + [0.7] * 230)
    runs(fake_run, results / "ablations/lattice_1330/runs", scene, "ghgg", {0: step(160, 300), 1: step(160, 300)})
    runs(fake_run, results / "ablations/lattice_532/runs", scene, "ghgg", {0: step(180, 300), 1: step(180, 300)})
    with_markers(results / "ablations/README.md", "ablations")

    assert result_pages.main(["ablations", "--results", str(results), "--readme"]) == 0

    stop, lattice, pick = json.loads((results / "ablations/ablations.json").read_text())
    assert stop["common_seeds"] == [0, 1] and stop["rows"][0]["first_0.8"] == 101
    assert [row["first_0.8"] for row in stop["rows_common_seeds"]] == [150, 170, 121, None]
    assert [run["stop_iteration"] for run in stop["rows"][0]["runs"]] == [80, 80, 80]
    # The reference's seeds 0-1 lie 50 apart, but it has a third; "never" has its third (seed 2); 0.6 has not.
    assert stop["verdicts"] == [
        "0.3 (the paper's) before 0.9 (seeds 0, 1): does not hold (150 against 121)",
        "0.3 (the paper's) before never (seeds 0, 1): holds (150 against not by 300)",
        "0.6: its two seeds reach 0.8 at 111 and 171, more than 40 apart: a third seed is due",
        *(f"never, seed {seed}: its close fraction first exceeds 0.6 at 71, 0.9 at not by 300; until then the run "
          "of that δ_stop and seed is this one" for seed in (0, 1, 2))]
    assert lattice["verdicts"] == [
        "14×19×5 = 1,330 (seeds 0, 1): 161 against 150 (+7.3%): within 15%",
        "14×19×2 = 532 (seeds 0, 1): 181 against 150 (+20.7%): beyond 15%"]
    assert pick["rows"] == [] and pick["verdicts"] == [
        "31×31×11 = 10,571 (the paper's): not run yet, so nothing to judge against"]
    assert (results / "ablations/stop_FetchPushLabyrinth.png").read_bytes()[:8] == PNG_SIGNATURE
    assert not (results / "ablations/lattice_FetchPickObstacle.png").exists()
    page = (results / "ablations/README.md").read_text()
    assert page.startswith("# Page\n\nbefore\n") and page.endswith("<!-- end of ablations tables -->\nafter\n")
    assert "old table" not in page
    assert "| 0.9 | 0, 1 | 300 | 120 | 121 | 122 | 1.0 | 121 | s0 121 (–), s1 121 (–) | 252 |" in page
    assert "| 0.3 (the paper's) | 0, 1, 2 | 300 | 100 | 101 | 102 | 1.0 | 150 |" in page
    assert "![δ_stop on FetchPushLabyrinth (first 0.8)](stop_FetchPushLabyrinth.png)" in page
    assert "Not run yet: 31×31×11 = 10,571 (the paper's), 11×15×9 = 1,485, 3×10×4 = 120." in page


def test_the_learned_distance_page_judges_ldhgg_by_the_issues_goals_on_its_own_seeds(fake_run, tmp_path):
    results = tmp_path / "results"
    pick = results / "pick_obstacle/finger_start/runs"
    runs(fake_run, pick, "FetchPickObstacle", "ghgg", {s: step(119, 200) for s in (0, 1, 2)})
    runs(fake_run, pick, "FetchPickObstacle", "hgg", {0: [0.0] * 200})
    # Over its three seeds LD-HGG reaches 0.9 at 102; over seed 0 alone, the one HGG has, never.
    runs(fake_run, results / "learned_distance/runs", "FetchPickObstacle", "ldhgg",
         {0: [0.0] * 200, 1: step(100, 200), 2: step(100, 200)})
    no_obstacle = results / "pick_noobstacle/finger_start/runs"
    runs(fake_run, no_obstacle, "FetchPickNoObstacle", "hgg", {s: step(59, 150) for s in (0, 1, 2)})
    runs(fake_run, results / "learned_distance/runs", "FetchPickNoObstacle", "ldhgg",
         {s: step(68, 150) for s in (0, 1)})
    (results / "learned_distance/runs/FetchPushLabyrinth-ldhgg-s0").mkdir(parents=True)
    (results / "learned_distance/runs/FetchPushLabyrinth-ldhgg-s0/progress.csv").write_text("")

    entries = {e["name"]: e for e in result_pages.make_page("learned-distance", results, readme=False)}

    assert entries["FetchPickObstacle"]["verdicts"] == ["LD-HGG: 0.9 at 102, by 150: met"]
    assert entries["FetchPickObstacle"]["rows_common_seeds"][2]["first_0.9"] is None
    assert [row["method"] for row in entries["FetchPickObstacle"]["rows"]] == ["hgg", "ghgg", "ldhgg"]
    assert entries["FetchPickNoObstacle"]["verdicts"] == ["LD-HGG: 0.9 at 70, by 71: met"]  # HGG's 61 + 10
    # An unreadable run is listed, not a crash.
    labyrinth = entries["FetchPushLabyrinth"]
    assert labyrinth["rows"] == [] and labyrinth["verdicts"] == ["LD-HGG: not run yet"]
    assert len(labyrinth["left_out"]) == 1 and labyrinth["left_out"][0].startswith(
        "LD-HGG: FetchPushLabyrinth-ldhgg-s0 (unreadable: ")
    assert (results / "learned_distance/FetchPickObstacle.png").exists()


def test_the_confirmation_page_judges_plus_by_its_goals_and_refuses_a_page_without_markers(fake_run, tmp_path):
    results, scene = tmp_path / "results", "FetchPushLabyrinth"
    runs(fake_run, results / "labyrinth/runs", scene, "ghgg", {s: step(210, 300) for s in (0, 1, 2)}, stop=100)
    runs(fake_run, results / "plus/confirm/runs", scene, "ghgg", {s: step(80, 300) for s in (0, 1, 2)}, preset="plus")
    (results / "benchmarks").mkdir(parents=True)
    (results / "benchmarks/recipes_plus.json").write_text(json.dumps({"scene": scene, "cases": {
        "paper": {"wall_s": 10.0}, "plus": {"wall_s": 12.0}, "her": {"wall_s": 8.0}}}))
    runs(fake_run, results / "plus/confirm/runs", "FetchPickAndThrow", "ghgg", {s: [0.6] * 600 for s in (0, 1)})
    under_way = fake_run(results / "plus/confirm/runs", "FetchPickAndThrow-ghgg-s2", [0.0] * 50, seed=2,
                         scene="FetchPickAndThrow")
    config = json.loads((under_way / "config.json").read_text())
    config["config"]["iterations"] = 600  # planned, not made yet
    (under_way / "config.json").write_text(json.dumps(config))
    hgg = results / "pick_obstacle/finger_start/runs"
    runs(fake_run, hgg, "FetchPickObstacle", "hgg", {0: [0.0] * 200, 1: [0.0] * 200})
    runs(fake_run, hgg, "FetchPickObstacle", "hgg", {2: [0.0] * 200}, stop=120)
    (results / "plus").mkdir(exist_ok=True)
    (results / "plus/README.md").write_text("# no markers\n")

    with pytest.raises(SystemExit, match="no markers; put the lines\n<!-- plus/confirm tables"):
        result_pages.main(["confirmation", "--results", str(results), "--readme"])

    entries = {e["name"]: e for e in json.loads((results / "plus/confirm/confirmation.json").read_text())}
    # Wall-clock: the paper recipe's 212 iterations, 100 with its curriculum (10 s) and 112 after its stop (HER's
    # 8 s), against plus's 82 at 12 s: 984 s against 1,896 s.
    assert entries["FetchPushLabyrinth-ghgg"]["verdicts"] == [
        "plus: 0.8 at 81, by 82: met", "plus: 0.9 at 82, by 121: met", "plus: final 1.0 at 300 (goal ≥ 0.95): met",
        "wall-clock to 0.9 (the median run's iterations at the seconds of results/benchmarks/recipes_plus.json): "
        "plus 0.27 h against the paper recipe's 0.53 h, 0.52× (goal ≤ 0.5×): missed"]
    # The unfinished third run is left out of the numbers, and said to be under way.
    assert entries["FetchPickAndThrow-ghgg"]["verdicts"] == ["plus: final 0.6 at 600 (goal ≥ 0.75): missed"]
    assert entries["FetchPickAndThrow-ghgg"]["left_out"] == ["plus: FetchPickAndThrow-ghgg-s2 (under way: 50 of 600)"]
    assert entries["FetchPickAndThrow-ghgg"]["rows"][0]["seeds"] == [0, 1]
    assert (results / "plus/confirm/FetchPushLabyrinth-ghgg.png").exists()
    # Where plus is the paper recipe's run of a seed, only while that run's curriculum never stopped.
    paper, plus = entries["FetchPickObstacle-hgg"]["rows"]
    assert paper["seeds"] == [0, 1, 2] and plus["seeds"] == [0, 1]
    assert entries["FetchPickObstacle-hgg"]["left_out"] == [
        "plus = the paper recipe's runs that never stopped: FetchPickObstacle-hgg-s2 (its curriculum stopped at 120, "
        "so plus's run of this seed differs from it and is not made)"]
    assert (results / "plus/README.md").read_text() == "# no markers\n"


def test_a_wall_clock_against_a_reference_that_never_gets_there_is_not_comparable():
    timing = {"threshold": 0.9, "groups": {"paper recipe": {"median_seconds": None, "ratio": None},
                                           "plus": {"median_seconds": 3600.0, "ratio": None}}}
    assert result_pages.wall_clock_line(timing, {"paper recipe": 100, "plus": 200}, 0.5).endswith(
        "plus 1.00 h against the paper recipe's not within its 100 iterations: not comparable")
