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
         preset: str = "paper") -> None:
    for seed, success in curves.items():
        fake_run(folder, f"{scene}-{method}-s{seed}", success, scene=scene, method=method, seed=seed, stop=stop,
                 preset=preset)


def with_markers(page: Path, folder: str) -> None:
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(f"# Page\n\nbefore\n<!-- {folder} tables: experiments/result_pages.py -->\nold table\n"
                    f"<!-- end of {folder} tables -->\nafter\n")


def test_the_ablation_page_judges_the_papers_orderings_over_the_seeds_every_setting_has(fake_run, tmp_path):
    results, scene = tmp_path / "results", "FetchPushLabyrinth"
    runs(fake_run, results / "labyrinth/runs", scene, "ghgg", {0: step(100, 300), 1: step(100, 300),
                                                                2: [0.0] * 300}, stop=80)
    runs(fake_run, results / "ablations/stop_0.6/runs", scene, "ghgg", {0: step(110, 300), 1: step(110, 300)})
    runs(fake_run, results / "ablations/stop_0.9/runs", scene, "ghgg", {0: step(90, 300), 1: step(90, 300)})
    runs(fake_run, results / "plus/confirm/runs", scene, "ghgg", {0: step(150, 300), 1: [0.0] * 300})
    runs(fake_run, results / "ablations/lattice_1330/runs", scene, "ghgg", {0: step(110, 300), 1: step(110, 300)})
    runs(fake_run, results / "ablations/lattice_532/runs", scene, "ghgg", {0: step(130, 300), 1: step(130, 300)})
    with_markers(results / "ablations/README.md", "ablations")

    assert result_pages.main(["ablations", "--results", str(results), "--readme"]) == 0

    stop, lattice, pick = json.loads((results / "ablations/ablations.json").read_text())
    # The reference's third seed never succeeds: over all three its median reaches 0.8 where two of them do, at
    # 101; the verdicts are read over seeds 0-1, the seeds every setting has.
    assert stop["common_seeds"] == [0, 1] and stop["rows"][0]["first_0.8"] == 101
    assert [run["stop_iteration"] for run in stop["rows"][0]["runs"]] == [80, 80, 80]
    assert stop["verdicts"] == [
        "0.3 (the paper's) before 0.9: does not hold (101 against 91)",
        "0.3 (the paper's) before never: holds (101 against not reached)",
        "never: its two seeds reach 0.8 at 151 and not reached, more than 40 apart: a third seed is due"]
    assert lattice["verdicts"] == ["14×19×5 = 1,330: 111 against 101 (+10%): within 15%",
                                   "14×19×2 = 532: 131 against 101 (+30%): beyond 15%"]
    assert pick["rows"] == [] and pick["not_run_yet"] == ["31×31×11 = 10,571 (the paper's)", "11×15×9 = 1,485",
                                                          "3×10×4 = 120"]
    assert (results / "ablations/stop_FetchPushLabyrinth.png").read_bytes()[:8] == PNG_SIGNATURE
    assert not (results / "ablations/lattice_FetchPickObstacle.png").exists()
    page = (results / "ablations/README.md").read_text()
    assert page.startswith("# Page\n\nbefore\n") and page.endswith("<!-- end of ablations tables -->\nafter\n")
    assert "old table" not in page and "| 0.9 | 0, 1 | 300 |" in page and "| 165 |" in page
    assert "![δ_stop on FetchPushLabyrinth (first 0.8)](stop_FetchPushLabyrinth.png)" in page
    assert "Not run yet: 31×31×11 = 10,571 (the paper's), 11×15×9 = 1,485, 3×10×4 = 120." in page


def test_the_learned_distance_page_judges_ldhgg_by_the_issues_goals(fake_run, tmp_path):
    results = tmp_path / "results"
    pick = results / "pick_obstacle/finger_start/runs"
    runs(fake_run, pick, "FetchPickObstacle", "ghgg", {s: step(119, 200) for s in (0, 1, 2)})
    runs(fake_run, pick, "FetchPickObstacle", "hgg", {s: [0.0] * 200 for s in (0, 1, 2)})
    runs(fake_run, results / "learned_distance/runs", "FetchPickObstacle", "ldhgg", {s: step(160, 200) for s in (0, 1)})
    no_obstacle = results / "pick_noobstacle/finger_start/runs"
    runs(fake_run, no_obstacle, "FetchPickNoObstacle", "hgg", {s: step(59, 150) for s in (0, 1, 2)})
    runs(fake_run, results / "learned_distance/runs", "FetchPickNoObstacle", "ldhgg", {s: step(68, 150) for s in (0, 1)})

    entries = {e["name"]: e for e in result_pages.make_page("learned-distance", results, readme=False)}

    # Judged over LD-HGG's own seeds, not only those HGG and G-HGG share with it.
    assert entries["FetchPickObstacle"]["verdicts"] == ["LD-HGG: 0.9 at 162, goal 150: missed (12 iterations late)"]
    assert [row["method"] for row in entries["FetchPickObstacle"]["rows"]] == ["hgg", "ghgg", "ldhgg"]
    assert entries["FetchPickNoObstacle"]["verdicts"] == ["LD-HGG: 0.9 at 70, by 71: met"]  # HGG's 61 + 10
    assert entries["FetchPushLabyrinth"]["verdicts"] == [] and entries["FetchPushLabyrinth"]["rows"] == []
    assert (results / "learned_distance/FetchPickObstacle.png").exists()


def test_the_confirmation_page_judges_plus_by_its_goals_and_refuses_a_page_without_markers(fake_run, tmp_path):
    results, scene = tmp_path / "results", "FetchPushLabyrinth"
    runs(fake_run, results / "labyrinth/runs", scene, "ghgg", {s: step(210, 300) for s in (0, 1, 2)}, stop=100)
    runs(fake_run, results / "plus/confirm/runs", scene, "ghgg", {s: step(80, 300) for s in (0, 1, 2)}, preset="plus")
    (results / "benchmarks").mkdir(parents=True)
    (results / "benchmarks/recipes_plus.json").write_text(json.dumps({"scene": scene, "cases": {
        "paper": {"wall_s": 10.0}, "plus": {"wall_s": 12.0}, "her": {"wall_s": 8.0}}}))
    runs(fake_run, results / "plus/confirm/runs", "FetchPickAndThrow", "ghgg", {s: [0.6] * 600 for s in (0, 1)})
    left_out = fake_run(results / "plus/confirm/runs", "FetchPickAndThrow-ghgg-s2", [0.0] * 50, seed=2,
                         scene="FetchPickAndThrow")
    config = json.loads((left_out / "config.json").read_text())
    config["config"]["iterations"] = 600  # planned, not made yet
    (left_out / "config.json").write_text(json.dumps(config))
    hgg = results / "pick_obstacle/finger_start/runs"
    runs(fake_run, hgg, "FetchPickObstacle", "hgg", {0: [0.0] * 200, 1: [0.0] * 200})
    runs(fake_run, hgg, "FetchPickObstacle", "hgg", {2: [0.0] * 200}, stop=120)
    (results / "plus").mkdir(exist_ok=True)
    (results / "plus/README.md").write_text("# no markers\n")

    with pytest.raises(SystemExit, match="has no lines '<!-- plus/confirm tables"):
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
    assert entries["FetchPickAndThrow-ghgg"]["left_out"] == ["FetchPickAndThrow-ghgg-s2 (under way: 50 of 600)"]
    assert entries["FetchPickAndThrow-ghgg"]["rows"][0]["seeds"] == [0, 1]
    assert (results / "plus/confirm/FetchPushLabyrinth-ghgg.png").exists()
    # Where plus is the paper recipe's run of a seed, only while that run's curriculum never stopped.
    paper, plus = entries["FetchPickObstacle-hgg"]["rows"]
    assert paper["seeds"] == [0, 1, 2] and plus["seeds"] == [0, 1]
    assert entries["FetchPickObstacle-hgg"]["left_out"] == [
        "FetchPickObstacle-hgg-s2 (its curriculum stopped at 120, so plus's run of this seed differs from it and is "
        "not made)"]
    assert (results / "plus/README.md").read_text() == "# no markers\n"
