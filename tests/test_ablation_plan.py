"""experiments/ablations.toml runs the paper's appendix ablations: its settings are the paper's, and they resolve."""

from __future__ import annotations

import math
from pathlib import Path

from ghgg.envs.checks import load_scene
from ghgg.runs.sweep import read_plan
from ghgg.training.config import TrainConfig, apply_overrides

ROOT = Path(__file__).resolve().parents[1]
# The paper's point counts of each scene's lattices and its δ_stop settings (appendix; 1.0: never stop).
PAPER_LATTICE_POINTS = {"FetchPushLabyrinth": {10_571, 1_330, 532}, "FetchPickObstacle": {10_571, 1_485, 120}}
PAPER_STOP_FRACTIONS = {0.3, 0.6, 0.9, 1.0}


def resolved_configs(plan: Path) -> list[TrainConfig]:
    configs = []
    for grid in read_plan(plan):
        for scene in grid["scenes"]:
            for seed in grid["seeds"]:
                configs.append(apply_overrides(TrainConfig(), [f"scene={scene}", f"seed={seed}", "method=ghgg",
                                                               f"iterations={grid['iterations']}", *grid["overrides"]]))
    return configs


def test_the_ablation_plan_has_the_papers_lattices_and_stop_fractions_with_two_seeds_or_more():
    configs = resolved_configs(ROOT / "experiments" / "ablations.toml")
    points: dict[str, set[int]] = {}
    for config in configs:
        shape = config.curriculum.graph_shape or load_scene(config.scene).graph_shape
        points.setdefault(config.scene, set()).add(math.prod(shape))
    assert points == PAPER_LATTICE_POINTS
    stops = {config.curriculum.stop_fraction or load_scene(config.scene).stop_fraction for config in configs
             if config.scene == "FetchPushLabyrinth"}
    assert stops == PAPER_STOP_FRACTIONS
    settings: dict[tuple, set[int]] = {}
    for config in configs:
        key = (config.scene, config.curriculum.graph_shape, config.curriculum.stop_fraction)
        settings.setdefault(key, set()).add(config.seed)
    assert all(len(seeds) >= 2 for seeds in settings.values()), settings
    labyrinth = [c for c in configs if c.scene == "FetchPushLabyrinth"]
    assert {c.curriculum.out_of_field.value for c in labyrinth} == {"extend"}  # as the reference runs were made


def test_the_queue_runs_the_same_ablation_settings():
    queued = {(c.scene, c.curriculum.graph_shape, c.curriculum.stop_fraction, c.seed, c.iterations)
              for c in resolved_configs(ROOT / "results" / "plan.toml")}
    ablation = {(c.scene, c.curriculum.graph_shape, c.curriculum.stop_fraction, c.seed, c.iterations)
                for c in resolved_configs(ROOT / "experiments" / "ablations.toml")
                if c.curriculum.graph_shape or c.curriculum.stop_fraction}
    assert ablation <= queued
