"""ghgg.analysis.report: the results page's judgements against the paper's band."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ghgg.analysis.report import RESULTS_END, RESULTS_START, judge_final, judge_first, write_report
from ghgg.analysis.summary import first_reaching, moving_average, paper_curve, write_summary


@pytest.mark.parametrize("ours, completed, planned, low, high, expected", [
    (165, 300, 300, 162, 170, "reproduced"),
    (165, 180, 300, 162, 170, "reproduced"),
    (206, 300, 300, 162, 170, "not reproduced"),
    (150, 300, 300, 162, 170, "not reproduced"),  # faster than three quarters of the paper's runs
    (None, 300, 300, 162, 170, "not reproduced"),  # every quartile of the paper got there by 170
    (None, 170, 300, 162, 170, "not reproduced"),
    (None, 120, 300, 162, 170, "pending"),
    (None, 300, 300, 250, None, "reproduced"),  # a quarter of the paper's runs never get there
    (None, 260, 300, 250, None, "reproduced"),  # so a first after 260 would be in the band too
    (None, 200, 300, 250, None, "pending"),
    (None, 200, 200, 339, None, "reproduced"),  # runs ending before the paper's band begins
    (None, 200, 200, 150, 339, "reproduced"),  # ... or before it ends
    (None, 300, 300, None, None, "reproduced"),
    (None, 116, 300, None, None, "pending"),  # the paper never gets there; ours may yet
    (40, 300, 300, None, None, "not reproduced"),
    (40, 116, 300, None, None, "not reproduced"),
])
def test_first_iteration_is_judged_against_the_band_of_first_iterations(ours, completed, planned, low, high, expected):
    verdict = judge_first(ours, completed, completed >= planned, low, high, paper=None)
    assert verdict.judgement == expected


def test_final_is_judged_against_the_paper_band_at_our_last_iteration():
    curve = {"iteration": np.arange(1, 11), "median": np.full(10, 0.5), "q25": np.full(10, 0.4),
             "q75": np.full(10, 0.6)}
    curve["q25"][-3:], curve["q75"][-3:] = 0.8, 0.9  # the band moves up at the end
    assert judge_final(0.5, 5, True, curve).judgement == "reproduced"
    assert judge_final(0.5, 10, True, curve).judgement == "not reproduced"
    assert judge_final(0.62, 5, True, curve).judgement == "reproduced"  # within the 0.02 tolerance
    assert judge_final(0.63, 5, True, curve).judgement == "not reproduced"
    assert judge_final(0.1, 5, False, curve).judgement == "pending"


def fake_summary(first_08, first_09, final, completed=300, planned=300) -> dict:
    return {"scenes": {"FetchPushLabyrinth": {"ghgg": {
        "runs": 3, "seeds": [0, 1, 2], "iterations_completed": completed, "iterations_planned": [planned] * 3,
        "first_iteration": {"0.5": None, "0.8": first_08, "0.9": first_09}, "final_median_smoothed": final}}}}


def test_page_and_readme_section_are_written_from_summaries(tmp_path):
    folder = tmp_path / "results" / "labyrinth"
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps(fake_summary(165, 240, 0.93)))
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\n{RESULTS_START}\nold table\n{RESULTS_END}\n\nafter\n")
    table = write_report([folder / "summary.json"], tmp_path / "results" / "README.md", readme=readme)
    assert "[FetchPushLabyrinth](labyrinth/) | G-HGG | 3 | 165 / 164" in table
    assert table.count("✓") == 3
    assert table.count("not run yet") == 11  # the paper's other settings, listed so the page shows what is missing
    page = (tmp_path / "results" / "README.md").read_text()
    assert page.startswith("# Results against the paper") and table in page
    text = readme.read_text()
    assert "old table" not in text and "(results/labyrinth/)" in text and text.endswith("\n\nafter\n")
    # The paper's 0.8 band on the Labyrinth, as the table states it, is where its quartile curves cross 0.8.
    curve = paper_curve("FetchPushLabyrinth", "ghgg")
    low, high = (first_reaching(curve["iteration"], moving_average(curve[q]), 0.8) for q in ("q75", "q25"))
    assert f"band {low}–{high}" in table and low < 164 < high


def test_a_setting_summarised_twice_is_refused(tmp_path):
    for name in ("a", "b"):
        (tmp_path / f"{name}.json").write_text(json.dumps(fake_summary(None, None, 0.0, completed=10)))
    with pytest.raises(ValueError, match="summarised twice"):
        write_report([tmp_path / "a.json", tmp_path / "b.json"], tmp_path / "out.md")


def test_runs_of_another_recipe_are_summarised_apart_and_tabled_beside_the_paper_recipe(tmp_path, fake_run):
    ramp = lambda start: [0.0] * start + [1.0] * (40 - start)  # noqa: E731  smoothed: 0.8 at start + 2, 1.0 after
    for seed in (0, 1, 2):
        fake_run(tmp_path / "runs", f"paper-s{seed}", ramp(30), seed=seed, scene="FetchPickNoObstacle")
        fake_run(tmp_path / "runs", f"plus-s{seed}", ramp(12), seed=seed, scene="FetchPickNoObstacle", preset="plus")
    summary = write_summary([tmp_path / "runs"], tmp_path / "results" / "summary.json")
    entries = summary["scenes"]["FetchPickNoObstacle"]
    assert set(entries) == {"ghgg", "ghgg+plus"}  # two medians, never one of both recipes
    assert entries["ghgg"]["preset"] == "paper" and entries["ghgg+plus"]["preset"] == "plus"
    assert entries["ghgg"]["first_iteration"]["0.9"] == 33 and entries["ghgg+plus"]["first_iteration"]["0.9"] == 15
    assert entries["ghgg+plus"]["paper"] == entries["ghgg"]["paper"]  # the paper's numbers beside both
    table = write_report([tmp_path / "results" / "summary.json"], tmp_path / "results" / "README.md")
    assert "G-HGG, plus" not in table and table.count("| [FetchPickNoObstacle](./) | G-HGG |") == 1
    page = (tmp_path / "results" / "README.md").read_text()
    paper_first = entries["ghgg"]["paper"]["first_iteration"]
    row = (f"| [FetchPickNoObstacle](./) | G-HGG | plus | 3 | 14 / 32 / {paper_first['0.8']} | "
           f"15 / 33 / {paper_first['0.9']} | 0.45 | 1.00 at 40 / 1.00 at 40 |")
    assert "## Other recipes" in page and row in page
    # Without runs of another recipe the page has no such section.
    write_summary([tmp_path / "runs" / f"paper-s{seed}" for seed in (0, 1, 2)], tmp_path / "paper.json")
    write_report([tmp_path / "paper.json"], tmp_path / "paper.md")
    assert "Other recipes" not in (tmp_path / "paper.md").read_text()
