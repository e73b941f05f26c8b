"""A real, seeded learning run small enough for CI: HER learns to push the block forward."""

import numpy as np
import pytest

from ghgg.core.agent import AgentConfig
from ghgg.envs.scenes import PUSH_FORWARD
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig, apply_overrides

pytestmark = pytest.mark.slow  # ~1 min: `make test-slow` (and CI) runs them, `make test` leaves them out

def test_her_learns_to_push_forward(tmp_path):
    config = TrainConfig(method="her", iterations=25, seed=0, episodes_per_iteration=10, rollout_batch=10,
                         updates_per_episode=10, warmup_steps=500, eval_episodes=20,
                         agent=AgentConfig(hidden_size=64, batch_size=128))
    rows = TrainingRun.create(config, tmp_path / "run", scene=PUSH_FORWARD).run(progress=False)
    success = np.array([row["test_success"] for row in rows])
    # Near the start the policy is near random, which ends 1-2 of the 20 test episodes on the goal by chance: 7 of
    # 20 would be luck of under 0.3 % per iteration. The task is not solved from the start; at the end it is.
    assert success[:3].max() <= 0.35, success
    assert success[-5:].mean() >= 0.7, success


def test_the_plus_recipe_keeps_hggs_curriculum_going_where_the_paper_recipe_stops_and_leaves_her_alone(tmp_path):
    """The same seeded push-forward task under both recipes. The paper's curriculum stops at iteration 2 there (its
    goals start near the targets); plus's never does, and until that stop the two runs are one. HER has no
    curriculum, so plus is the paper recipe for it, iteration for iteration. (plus does not learn this task sooner:
    results/plus/push_forward_stop.jsonl, so the test holds it to what it changes, not to a speed-up.)"""
    rows = {}
    for method in ("her", "hgg"):
        for preset in ("paper", "plus"):
            config = apply_overrides(
                TrainConfig(method=method, iterations=4, seed=0, episodes_per_iteration=10, rollout_batch=10,
                            updates_per_episode=10, warmup_steps=500, eval_episodes=20,
                            agent=AgentConfig(hidden_size=64, batch_size=128)), [f"preset={preset}"])
            run_dir = tmp_path / f"{method}-{preset}"
            rows[method, preset] = TrainingRun.create(config, run_dir, scene=PUSH_FORWARD).run(progress=False)

    def learning(run):  # NaN losses where an iteration made no update (the warm-up)
        return np.array([[row[key] for key in ("test_success", "explore_success", "critic_loss", "q_mean")]
                         for row in run], dtype=float)

    def same(a, b):
        return np.array_equal(a, b, equal_nan=True)

    assert same(learning(rows["her", "plus"]), learning(rows["her", "paper"]))
    stopped_at = rows["hgg", "paper"][-1]["goals_stopped"]
    assert 1 <= stopped_at < 4 and rows["hgg", "plus"][-1]["goals_stopped"] == 0
    assert same(learning(rows["hgg", "plus"])[:stopped_at], learning(rows["hgg", "paper"])[:stopped_at])
    assert not same(learning(rows["hgg", "plus"]), learning(rows["hgg", "paper"]))
