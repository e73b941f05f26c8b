"""What the tests share, as fixtures (test modules never import one another): `fake_run`, a run directory written
by hand."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from ghgg.envs.scenes import SCENES, scene_to_dict
from ghgg.runs.rundir import PROGRESS_COLUMNS

# ------------------------------------------------------------------------------------ run directories by hand

FAKE_RUN_EPISODES = 4  # episodes per iteration in fake_run's goal files


@pytest.fixture(scope="session")
def fake_run():
    """fake_run(root, name, success, *, method, seed, stop, scene, goals, progress): a run directory written by hand,
    no training: config.json, progress.csv (test_success = `success`, goals_stopped = `stop` from iteration `stop`
    on) and, with `goals`, goals/NNNNNN.npz whose exploration goals of iteration i lie at x = 1.1 + 0.01 i (so a
    picture's points tell their iteration), FAKE_RUN_EPISODES = 4 an iteration."""
    return _fake_run


def _fake_run(root, name, success, *, method="ghgg", seed=0, stop=0, scene="FetchPushLabyrinth", goals=False,
              progress=True):
    run_dir = root / name
    (run_dir / "goals").mkdir(parents=True)
    (run_dir / "config.json").write_text(json.dumps({
        "ghgg_version": "0.1.0",
        "config": {"scene": scene, "method": method, "seed": seed, "iterations": len(success)},
        "scene_definition": scene_to_dict(SCENES[scene])}))
    if progress:
        with open(run_dir / "progress.csv", "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(PROGRESS_COLUMNS)
            for iteration, value in enumerate(success, start=1):
                row = dict.fromkeys(PROGRESS_COLUMNS, 0)
                row.update(iteration=iteration, test_success=value, goals_stopped=stop if stop and iteration >= stop
                           else 0)
                writer.writerow([row[c] for c in PROGRESS_COLUMNS])
    if goals:
        k = FAKE_RUN_EPISODES
        rng = np.random.default_rng(seed)
        scene_ = SCENES[scene]
        for iteration in range(1, len(success) + 1):
            targets = scene_.goal.sample(rng, k)
            exploration = targets.copy() if method == "her" or (stop and iteration > stop) else \
                np.column_stack([np.full(k, 1.1 + 0.01 * iteration), np.linspace(0.6, 0.9, k), np.full(k, 0.425)])
            np.savez(run_dir / "goals" / f"{iteration:06d}.npz", target_goals=targets, exploration_goals=exploration,
                     object_starts=scene_.sample_object_starts(rng, k), achieved_final=exploration,
                     stopped=np.array(method == "her" or bool(stop and iteration >= stop)))
    return run_dir
