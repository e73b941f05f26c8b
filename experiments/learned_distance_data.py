"""Is LD-HGG short of a model or of data? Its learned distance refitted on another run's trajectories.

LD-HGG learns its distance from the curriculum's pool of achieved trajectories. Where its runs fail, two causes can
be told apart: the model cannot represent the way round a wall, or the pool holds no trajectory that went round it.
For each given run this script rebuilds the pool an LD-HGG curriculum fed the run's exploration episodes (its
`replay/` files) would have had: the trajectories whose object moved, the last `pool_size` of them. It fits a fresh
`LearnedDistance` with LD-HGG's settings on it once per iteration, as an LD-HGG run does before each matching.
It then reports, for the distance each pool gave:

- its rank agreement with the graph distance from the object start over a plane of the field (as `ghgg plot
  distance`; the straight line's agreement is the bar);
- how many of the pool's trajectories took the object over the obstacles (above their top);
- which exploration goals the first run's next matching (its newest checkpoint's pool and critic) would pick with
  that distance: their median height and the share raised more than `GOAL_RAISED_BY` above the rest height.

Run on an LD-HGG run and a G-HGG run of the same scene and seed: if the distance of the G-HGG pool learns the wall
and leads the LD-HGG run's own matching up, while the LD-HGG pool's does neither, the model is not what is missing,
the trajectories over the wall are.

    .venv/bin/python experiments/learned_distance_data.py \\
        runs/learned_distance/FetchPickObstacle-ldhgg-s0 runs/screen/paper_control/FetchPickObstacle-ghgg-s0 \\
        --iterations 50,100,150,200 --view side --out results/learned_distance/data
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ghgg.analysis.diagnostics import GOAL_RAISED_BY
from ghgg.analysis.distances import distance_figure, plane_maps
from ghgg.analysis.plots import save_figure
from ghgg.core import agent
from ghgg.core.curriculum import GoalCurriculum, Method, ValueFunction, match_goals
from ghgg.core.learned_distance import LearnedDistance
from ghgg.envs.scenes import Scene
from ghgg.runs.checkpoint import read_arrays
from ghgg.runs.loading import load_agent
from ghgg.runs.rundir import load_run_config, newest_checkpoint, saved_iterations
from ghgg.training.config import TrainConfig


def replayed_pools(run_dir: Path, iterations: list[int], *, seed: int = 0):
    """Yield (iteration, LD-HGG curriculum) at each of `iterations`, as an LD-HGG curriculum fed this run's
    exploration episodes would be at that iteration's matching: the episodes of iterations 1..N−1 offered to its
    pool, and one fit on the pool before each matching from iteration 2 on (N−1 fits at N)."""
    config, scene = load_run_config(run_dir)
    stored = set(saved_iterations(run_dir, "replay"))
    if 1 not in stored:
        raise SystemExit(f"{run_dir}: replay/ lacks iteration 1 (a run keeps only its replay buffer's last "
                         "iterations, so the pool cannot be rebuilt)")
    last = 1
    while last + 1 in stored:
        last += 1
    if max(iterations) > last + 1:
        print(f"{run_dir}: replay/ ends at iteration {last}; iterations {[i for i in iterations if i > last + 1]} "
              "skipped", flush=True)
    curriculum = None
    rng = np.random.default_rng(seed)
    final = min(max(iterations), last + 1)
    for iteration in range(1, final + 1):
        if curriculum is not None:  # iteration 1 matches nothing: its pool is empty
            curriculum.metric.fit(curriculum.pool.trajectories[:len(curriculum.pool)], rng)
        if iteration in iterations:
            yield iteration, curriculum
        if iteration == final:
            return
        episodes = read_arrays(run_dir / "replay" / f"{iteration:06d}.npz")
        if curriculum is None:
            curriculum = GoalCurriculum(scene, Method.LDHGG, config.curriculum, obs_dim=episodes["obs"].shape[-1],
                                        gamma=config.agent.gamma, seed=seed)
        curriculum.add_trajectories(episodes["achieved_goal"], episodes["obs"][:, 0])


def over_the_obstacles(trajectories: np.ndarray, scene: Scene) -> float:
    """Fraction of trajectories [P, T+1, 3] whose object rose above the highest obstacle's top at some step."""
    if not scene.obstacles:
        return 0.0
    top = max(float(o.center[2] + o.half_size[2]) for o in scene.obstacles)
    return float(np.mean(trajectories[..., 2].max(axis=1) > top))


class NextMatching(NamedTuple):
    """What a run's next matching reads: its newest checkpoint's pool and critic, and target tasks drawn with
    seed 0."""

    config: TrainConfig
    scene: Scene
    iteration: int  # the checkpoint's
    value_fn: ValueFunction
    curriculum: GoalCurriculum  # the run's, its pool and (for LD-HGG) distance restored
    trajectories: np.ndarray  # [P, T+1, 3], padded as the matching sees them
    initial_obs: np.ndarray  # [P, obs_dim]
    object_starts: np.ndarray  # [K, 3]
    targets: np.ndarray  # [K, 3]

    def value_scale(self, metric) -> float:
        """max_dis·(1−γ)/L under `metric`, max_dis drawn with seed 0."""
        config = self.config
        curriculum = GoalCurriculum(self.scene, Method.LDHGG, config.curriculum, obs_dim=self.initial_obs.shape[1],
                                    gamma=config.agent.gamma, metric=metric)
        return (curriculum.estimate_max_dis(np.random.default_rng(0)) * (1 - config.agent.gamma)
                / config.curriculum.lipschitz)


def next_matching(run_dir: Path, tasks: int | None = None) -> NextMatching:
    """tasks: target tasks to match (default: the run's episodes per iteration, as it matches them)."""
    config, scene, state, iteration = load_agent(run_dir)
    tasks = config.episodes_per_iteration if tasks is None else tasks
    saved = read_arrays(newest_checkpoint(run_dir)[0] / "curriculum.npz")
    curriculum = GoalCurriculum(scene, config.method, config.curriculum, obs_dim=saved["pool.initial_obs"].shape[1],
                                gamma=config.agent.gamma)
    curriculum.load_state_dict(saved)
    trajectories, initial_obs = curriculum.pool.padded(config.curriculum.pool_size)
    rng = np.random.default_rng(0)
    object_starts, targets = scene.sample_object_starts(rng, tasks), scene.goal.sample(rng, tasks)
    return NextMatching(config, scene, iteration,
                        lambda obs, goals: np.asarray(agent.value(state, obs, goals)), curriculum,
                        trajectories, initial_obs, object_starts, targets)


def goal_heights(goals: np.ndarray, scene: Scene) -> dict[str, float]:
    rest = scene.object_start.center[2]
    return {"goals_raised": round(float(np.mean(goals[:, 2] > rest + GOAL_RAISED_BY)), 2),
            "goal_z_median": round(float(np.median(goals[:, 2])), 3)}


def matched_goals(matching: NextMatching, distance: LearnedDistance, point_bonus: np.ndarray | None = None
                  ) -> np.ndarray:
    """The exploration goals [K, 3] the matching picks with `distance` (and `point_bonus`, see `match_goals`)."""
    goals, _, _ = match_goals(matching.trajectories, matching.initial_obs, matching.object_starts, matching.targets,
                              metric=distance, value_fn=matching.value_fn, value_scale=matching.value_scale(distance),
                              start_distance_weight=matching.config.curriculum.start_distance_weight,
                              point_bonus=point_bonus)
    return goals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories of one scene, with replay/ files")
    parser.add_argument("--iterations", default="50,100", help="comma-separated iterations (default 50,100)")
    parser.add_argument("--view", default="side", choices=("top", "side", "front"))
    parser.add_argument("--out", type=Path, required=True, help="folder for the JSON and the picture")
    args = parser.parse_args()
    iterations = sorted(int(i) for i in args.iterations.split(","))
    if iterations[0] < 2:
        parser.error("--iterations: from 2 on (iteration 1 matches with an empty pool)")
    rows, distances = [], {}
    config, scene = load_run_config(args.runs[0])
    for run_dir in args.runs:
        run_config, run_scene = load_run_config(run_dir)
        if run_scene.name != scene.name:
            raise SystemExit(f"{run_dir}: scene {run_scene.name}, the first run's is {scene.name}")
        for iteration, curriculum in replayed_pools(run_dir, iterations):
            pool = curriculum.pool.trajectories[:len(curriculum.pool)]
            label = f"{run_config.method.value} {run_dir.name.rsplit('-', 1)[-1]}'s pool, iteration {iteration}"
            distances[label] = snapshot = LearnedDistance(run_config.curriculum.learned_distance, seed=0)
            snapshot.load_state_dict(curriculum.metric.state_dict())  # the curriculum's goes on learning
            rows.append({"run": run_dir.name, "iteration": iteration, "label": label, "pool": len(pool),
                         "over_the_obstacles": round(over_the_obstacles(pool, scene), 4)})
            print(json.dumps(rows[-1]), flush=True)
    maps = plane_maps(scene, config, distances, args.view)
    matching = next_matching(args.runs[0])
    for row in rows:
        row["agreement_with_graph"] = round(maps["agreement"][row["label"]], 4)
        row.update({f"first_runs_{key}": value
                    for key, value in goal_heights(matched_goals(matching, distances[row["label"]]), scene).items()})
    args.out.mkdir(parents=True, exist_ok=True)
    stem = f"{scene.name}_{args.view}"
    png = save_figure(distance_figure(maps, title=f"{scene.name}: the learned distance refitted on each run's pool"),
                      args.out / f"{stem}.png")
    result = {"command": "experiments/learned_distance_data.py " + " ".join(str(r) for r in args.runs)
              + f" --iterations {args.iterations} --view {args.view} --out {args.out}",
              "view": args.view, "straight_line_agreement": round(maps["straight_agreement"], 4), "rows": rows,
              "png": str(png)}
    (args.out / f"{stem}.json").write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
