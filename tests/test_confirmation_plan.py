"""The improved recipe's confirmation in results/plan.toml is the paper-recipe runs' protocol with `preset=plus` on
top, on all four scenes: nothing else may differ, and each plus run has a paper-recipe run of its seed (committed,
experiments/paper_grid.toml, or queued), or the comparison says nothing of the recipe. Where no plus run is
queued, the paper-recipe runs are the plus runs, which holds only while their curriculum never stopped."""

from __future__ import annotations

import sys
from pathlib import Path

from ghgg.analysis.summary import load_run
from ghgg.envs.scenes import PAPER_SCENES
from ghgg.runs.sweep import read_plan

ROOT = Path(__file__).resolve().parents[1]
PLUS = "preset=plus"
sys.path.insert(0, str(ROOT / "experiments"))
from result_pages import HGG_NEVER_STOPPED  # noqa: E402  (the confirmation page's: its plus runs are these)


def cells(plan: Path) -> dict[tuple, set[tuple]]:
    """(scene, method, seed, recipe) -> {(iterations, the other overrides)}: every run of a plan."""
    found: dict[tuple, set[tuple]] = {}
    for grid in read_plan(plan):
        recipe = "plus" if PLUS in grid["overrides"] else "paper"
        rest = tuple(sorted(set(grid["overrides"]) - {PLUS}))
        for scene in grid["scenes"]:
            for method in grid["methods"]:
                for seed in grid["seeds"]:
                    found.setdefault((scene, method, seed, recipe), set()).add((grid["iterations"], rest))
    return found


def test_each_plus_run_has_a_paper_recipe_run_of_its_seed_with_the_same_protocol():
    queued = cells(ROOT / "results" / "plan.toml")
    paper = cells(ROOT / "experiments" / "paper_grid.toml")
    for key, runs in queued.items():
        if key[3] == "paper":
            paper.setdefault(key, set()).update(runs)
    plus = {key[:3]: runs for key, runs in queued.items() if key[3] == "plus"}
    for (scene, method, seed), runs in plus.items():
        (protocol,) = runs
        assert protocol in paper.get((scene, method, seed, "paper"), set()), (scene, method, seed, protocol)
    seeds: dict[tuple, set[int]] = {}
    for scene, method, seed in plus:
        seeds.setdefault((scene, method), set()).add(seed)
    # G-HGG on every scene, three seeds (FetchPickAndThrow two, as its committed runs of 600 each); HGG where its
    # paper-recipe curriculum stops, and on the other scenes 3 paper-recipe seeds, committed or queued.
    expected = {(scene, "ghgg"): {0, 1} if scene == "FetchPickAndThrow" else {0, 1, 2} for scene in PAPER_SCENES}
    expected |= {(scene, "hgg"): {0, 1, 2} for scene in PAPER_SCENES if scene not in HGG_NEVER_STOPPED}
    assert seeds == expected
    for scene in HGG_NEVER_STOPPED:
        assert {seed for (s, method, seed, recipe) in paper if (s, method) == (scene, "hgg")} >= {0, 1, 2}


def test_where_no_plus_hgg_run_is_queued_every_committed_paper_recipe_hgg_run_never_stopped():
    for scene, folder in HGG_NEVER_STOPPED.items():
        runs = [load_run(run_dir) for run_dir in sorted((ROOT / "results" / folder).glob(f"{scene}-hgg-s*"))]
        assert runs and all(run.method == "hgg" and run.stop_iteration == 0 for run in runs), scene
        assert all(len(run.iterations) == run.planned_iterations for run in runs), scene
