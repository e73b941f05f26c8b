"""The improved recipe's confirmation in results/plan.toml is the paper-recipe runs' protocol with `preset=plus` on
top, on all four scenes: nothing else may differ, and each plus run has a paper-recipe run of its seed (committed,
experiments/paper_grid.toml, or queued), or the comparison says nothing of the recipe."""

from __future__ import annotations

from pathlib import Path

from ghgg.envs.scenes import PAPER_SCENES
from ghgg.runs.sweep import read_plan

ROOT = Path(__file__).resolve().parents[1]
PLUS = "preset=plus"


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
    # G-HGG and HGG on every scene, three seeds; FetchPickAndThrow's G-HGG two, as its committed runs (600 each)
    expected = {(scene, method): {0, 1} if (scene, method) == ("FetchPickAndThrow", "ghgg") else {0, 1, 2}
                for scene in PAPER_SCENES for method in ("ghgg", "hgg")}
    assert seeds == expected
