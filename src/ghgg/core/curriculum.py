"""Exploration-goal curricula: HER (the target goals), HGG (Euclidean matching) and G-HGG (graph matching).

Before every iteration HGG picks one exploration goal per target task (s0*_j, g*_j) from a pool of past
achieved trajectories τ_i (object positions) with their initial states s0_i. The cost of giving target j
the trajectory i is

    w(i, j) = c · ‖m(s0*_j) − m(s0_i)‖ + min_t ( d(g*_j, τ_i(t)) − V(s0_i ⊕ τ_i(t)) · max_dis · (1 − γ) / L )

with m(s) the initial object position, V the critic's value clipped to [−1/(1−γ), 0] and max_dis the largest
initial-object-to-target distance of the task distribution. An exact min-cost assignment gives every target a
distinct pool entry; its argmin point τ_i(t*) plus N(0, threshold²) noise on x and y is the exploration goal.
HGG uses the Euclidean distance for d, G-HGG the obstacle graph's shortest-path distance; both stop generating
goals for good once a fraction δ_stop of them lies within the threshold of target goals. LD-HGG learns d from the
pool's trajectories (`ghgg.core.learned_distance`). Optionally (`CurriculumConfig.frontier_bonus`, off by default)
each point's term inside the min is lowered by β times its distance to the k-th nearest achieved point (`frontier`).
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from ghgg.core.checks import FieldChecks, is_integer
from ghgg.core.graph import GRAPH_MARGIN, ObstacleGraph, OutOfField
from ghgg.core.line_of_sight import LineOfSightGraph
from ghgg.core.learned_distance import LearnedDistance, LearnedDistanceConfig

if TYPE_CHECKING:  # the scene model is read, never imported: core sits below ghgg.envs
    from ghgg.envs.scenes import Box, Scene


class Method(enum.Enum):
    """How exploration goals are chosen."""

    HER = "her"  # the target goals themselves
    HGG = "hgg"  # matching with the Euclidean distance
    GHGG = "ghgg"  # matching with the obstacle-graph distance
    LDHGG = "ldhgg"  # matching with a distance learned from the achieved trajectories (no obstacle geometry)

    @classmethod
    def parse(cls, value: str | Method) -> Method:
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"method: expected one of {[m.value for m in cls]}, found {value!r}") from None

    @classmethod
    def _missing_(cls, value: object) -> Method | None:
        """Any case: "GHGG" is Method.GHGG (as TrainConfig took it before it held the enum)."""
        return next((m for m in cls if isinstance(value, str) and m.value == value.lower()), None)


@dataclass(frozen=True)
class CurriculumConfig:
    """HGG / G-HGG hyperparameters (authors' defaults)."""

    start_distance_weight: float = 3.0  # c: weight of the initial-object-position distance (1)
    lipschitz: float = 5.0  # L: the value term is scaled by max_dis·(1−γ)/L (1)
    pool_size: int = 1000  # achieved trajectories kept for matching (trajectories)
    min_object_motion: float = 0.01  # a trajectory enters the pool only if the object moved more than this (m)
    goal_noise: bool = True  # add N(0, threshold²) on x and y to each matched goal (as the authors)
    # σ (m) of a half-normal lift |N(0, σ²)| added to each exploration goal's height, up to the field's top, on
    # scenes whose fingers are free (a pushed block cannot rise): goals a little above what was achieved, so the
    # goal-conditioned policy is asked to lift before any lift is in the pool. 0: the authors' goals.
    lift_noise: float = 0.0
    # β (1): a pool point's matching cost is lowered by β times its distance to the k-th nearest achieved point
    # (`frontier_neighbours`), where it lies inside the scene's field, so rarely reached points are asked for
    # (`frontier_bonus`). A count-based frontier term for LD-HGG, whose distance knows only where the object has
    # been; the field keeps it from rewarding falls off the table. 0: HGG's cost.
    frontier_bonus: float = 0.0
    frontier_neighbours: int = 10  # k
    max_dis_samples: int = 1000  # resets used to estimate max_dis (tasks)
    # δ_stop; None: the scene's (Scene.stop_fraction), for HGG as for G-HGG (the authors ran both with the stop);
    # 1 never stops (the close fraction cannot exceed 1)
    stop_fraction: float | None = None
    stop_check_targets: int = 50  # fresh target goals for the stop check (goals)
    graph_shape: tuple[int, int, int] | None = None  # G-HGG lattice n_x×n_y×n_z; None: the scene's (Scene.graph_shape)
    graph_margin: float = GRAPH_MARGIN  # safety margin added to obstacle half-sizes when removing lattice points (m)
    # graph value outside the field or on a blocked lattice point: AUTHORS (9999, their code) or EXTEND (finite; it
    # lets a block falling off the table beside a wall's end look past the wall, see ghgg.core.graph)
    out_of_field: OutOfField = OutOfField.AUTHORS
    # most lattice steps per axis a graph edge spans: 1 is the authors' 26-neighbourhood; 2 or 3 bring slanted paths
    # within 4.9 / 2.5 % of the straight line (ghgg.core.graph), at 3.5 / 9 times the edges
    graph_neighbourhood: int = 1
    # G-HGG's distance is the straight line's wherever it misses every obstacle, the graph's elsewhere
    # (ghgg.core.line_of_sight); False: the authors' graph distance everywhere
    line_of_sight: bool = False
    learned_distance: LearnedDistanceConfig = field(default_factory=LearnedDistanceConfig)  # LD-HGG's distance

    def __post_init__(self) -> None:
        """Raise SettingError naming the first field outside its allowed range (an out_of_field string given in
        Python becomes the enum). What depends on the scene (the lattice's size) is checked with the scene."""
        check = FieldChecks(self, "curriculum")
        for name in ("start_distance_weight", "min_object_motion"):
            check.number(name, low=0)
        check.number("lipschitz", low=0, low_open=True)
        check.number("frontier_bonus", low=0, fix="e.g. curriculum.frontier_bonus=0 (HGG's cost) or 4")
        for name in ("pool_size", "max_dis_samples", "stop_check_targets", "frontier_neighbours"):
            check.integer(name, minimum=1)
        check.integer("graph_neighbourhood", minimum=1,
                      fix="e.g. curriculum.graph_neighbourhood=1 (the authors' 26-neighbourhood), 2 or 3")
        check.flag("goal_noise")
        check.number("lift_noise", low=0, fix="e.g. curriculum.lift_noise=0 (the authors' goals) or 0.05")
        check.flag("line_of_sight")
        if self.stop_fraction is not None:
            check.number("stop_fraction", low=0, high=1,
                         fix="e.g. curriculum.stop_fraction=0.3, 1 (never stop) or none (the scene's)")
        if self.graph_shape is not None and not (
                isinstance(self.graph_shape, tuple) and len(self.graph_shape) == 3
                and all(is_integer(n) and n >= 2 for n in self.graph_shape)):
            raise check.error("graph_shape", "3 integers >= 2 (n_x x n_y x n_z) or none (the scene's)",
                              fix="e.g. curriculum.graph_shape=31x31x11")
        check.number("graph_margin", low=0)
        check.choice("out_of_field", OutOfField)


class Metric(Protocol):
    def distance(self, points: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """points[..., 3], targets[K, 3] -> distances [..., K]."""


class EuclideanMetric:
    """HGG's metric."""

    def distance(self, points: np.ndarray, targets: np.ndarray) -> np.ndarray:
        points = np.asarray(points, np.float32)
        targets = np.asarray(targets, np.float32)
        return np.linalg.norm(points[..., None, :] - targets, axis=-1)


# (initial observations [M, obs_dim], goals [M, 3]) -> clipped values [M]
ValueFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


class TrajectoryPool:
    """Ring buffer of achieved trajectories τ_i [T+1, 3] with the initial observations s0_i."""

    def __init__(self, capacity: int, horizon: int, obs_dim: int) -> None:
        self.capacity = capacity
        self.trajectories = np.zeros((capacity, horizon + 1, 3), np.float32)  # [P, T+1, 3]
        self.initial_obs = np.zeros((capacity, obs_dim), np.float32)  # [P, obs_dim]
        self.count = 0  # trajectories ever inserted

    def __len__(self) -> int:
        return min(self.count, self.capacity)

    def insert(self, trajectories: np.ndarray, initial_obs: np.ndarray) -> None:
        for trajectory, obs in zip(trajectories, initial_obs):
            slot = self.count % self.capacity
            self.trajectories[slot] = trajectory
            self.initial_obs[slot] = obs
            self.count += 1

    def padded(self, length: int) -> tuple[np.ndarray, np.ndarray]:
        """At least `length` entries, cycling the stored ones when fewer are stored (as the authors' pad())."""
        n = len(self)
        index = np.arange(max(length, n)) % n
        return self.trajectories[index], self.initial_obs[index]

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"trajectories": self.trajectories, "initial_obs": self.initial_obs, "count": np.array(self.count)}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        for key in ("trajectories", "initial_obs"):
            if state[key].shape != getattr(self, key).shape:
                raise ValueError(f"pool.{key}: expected shape {getattr(self, key).shape}, found {state[key].shape}")
            getattr(self, key)[...] = state[key]
        self.count = int(state["count"])


def trajectory_values(trajectories: np.ndarray, initial_obs: np.ndarray, value_fn: ValueFunction) -> np.ndarray:
    """V(s0_i ⊕ τ_i(t)) [P, T+1]: the critic's value of reaching each point of each trajectory [P, T+1, 3] from the
    observation [P, obs_dim] the trajectory started from."""
    n_pool, n_points = trajectories.shape[:2]
    values = value_fn(np.repeat(initial_obs, n_points, axis=0), trajectories.reshape(-1, 3))
    return np.asarray(values, np.float32).reshape(n_pool, n_points)


def frontier(trajectories: np.ndarray, achieved: np.ndarray, field: Box | None, neighbours: int) -> np.ndarray:
    """Each point's distance [P, T+1] to its `neighbours`-th nearest point of `achieved` [N, 3] (every 20th, for
    speed), 0 outside `field` (None: everywhere): large where few achieved points lie."""
    sample = achieved.reshape(-1, 3)[::20]
    k = min(neighbours + 1, len(sample))  # +1: a pool point is its own nearest neighbour
    nearest = cKDTree(sample).query(trajectories.reshape(-1, 3), k=k)[0]
    gap = (nearest if nearest.ndim == 1 else nearest[:, -1]).reshape(trajectories.shape[:2])
    return gap if field is None else np.where(field.contains(trajectories), gap, 0.0)


def match_goals(trajectories: np.ndarray, initial_obs: np.ndarray, target_initial_positions: np.ndarray,
                target_goals: np.ndarray, *, metric: Metric, value_fn: ValueFunction, value_scale: float,
                start_distance_weight: float, point_bonus: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """HGG's min-cost matching of K targets to P ≥ K pool trajectories.

    Args:
        trajectories: [P, T+1, 3] achieved object positions τ_i(t).
        initial_obs: [P, obs_dim] the observation s0_i each trajectory started from.
        target_initial_positions: [K, 3] initial object positions m(s0*_j) of the target tasks.
        target_goals: [K, 3] target goals g*_j.
        value_scale: max_dis·(1−γ)/L, the weight of the value term.
        point_bonus: [P, T+1] subtracted from each point's cost (the frontier term), or None.

    Returns:
        goals [K, 3] (τ_i(t*) of the trajectory matched to each target), matched pool index [K], cost [K].
    """
    values = trajectory_values(trajectories, initial_obs, value_fn)  # [P, T+1]
    distance = metric.distance(trajectories, target_goals)  # d(τ_i(t), g*_j), [P, T+1, K]
    point_cost = distance - value_scale * values[:, :, None]  # [P, T+1, K]
    if point_bonus is not None:
        point_cost = point_cost - point_bonus[:, :, None]
    best_t = np.argmin(point_cost, axis=1)  # [P, K]
    best_cost = np.take_along_axis(point_cost, best_t[:, None, :], axis=1)[:, 0, :]  # [P, K]
    # m(s0_i) is the trajectory's first point: the object position it started from.
    start_distance = np.linalg.norm(trajectories[:, None, 0] - target_initial_positions[None], axis=-1)  # [P, K]
    cost = start_distance_weight * start_distance + best_cost  # [P, K]
    rows, columns = linear_sum_assignment(cost)  # every target gets a distinct pool entry
    matched = np.empty(len(target_goals), int)
    matched[columns] = rows
    chosen_t = best_t[matched, np.arange(len(target_goals))]
    goals = trajectories[matched, chosen_t]
    return goals, matched, cost[matched, np.arange(len(target_goals))]


def close_fraction(goals: np.ndarray, fresh_targets: np.ndarray, threshold: float) -> float:
    """Fraction of goals [K, 3] within `threshold` of any of the fresh target goals [M, 3]."""
    distance = np.linalg.norm(goals[:, None, :] - fresh_targets[None], axis=-1)
    return float(np.mean(distance.min(axis=1) < threshold))


class GoalCurriculum:
    """Chooses exploration goals each iteration; one interface for HER, HGG and G-HGG."""

    def __init__(self, scene: Scene, method: Method, config: CurriculumConfig, *, obs_dim: int, gamma: float,
                 metric: Metric | None = None, seed: int = 0) -> None:
        """seed: initialises a learned distance (LD-HGG); the other metrics have no randomness."""
        self.scene = scene
        self.method = method
        self.config = config
        self.gamma = gamma
        self.pool = TrajectoryPool(config.pool_size, scene.max_episode_steps, obs_dim)
        if metric is None and method is not Method.HER:
            metric = make_metric(scene, method, config, seed)
        self.metric = metric
        self.stop_fraction = None if method is Method.HER else (
            scene.stop_fraction if config.stop_fraction is None else config.stop_fraction)
        self.stopped_at: int | None = None  # iteration at which the stop condition fired
        self.max_dis: float | None = None
        self.last_close_fraction = float("nan")

    @property
    def active(self) -> bool:
        """Whether goals are still generated (not HER, stop condition not fired)."""
        return self.method is not Method.HER and self.stopped_at is None

    def estimate_max_dis(self, rng: np.random.Generator) -> float:
        """Largest initial-object-to-target distance under the metric over `max_dis_samples` drawn tasks."""
        n = self.config.max_dis_samples
        starts = self.scene.object_start.sample(rng, n)
        goals = self.scene.goal.sample(rng, n)
        return float(np.diagonal(self.metric.distance(starts, goals)).max())

    def add_trajectories(self, trajectories: np.ndarray, initial_obs: np.ndarray) -> None:
        """Keep the trajectories [E, T+1, 3] whose object moved more than min_object_motion (first vs last)."""
        moved = np.linalg.norm(trajectories[:, -1] - trajectories[:, 0], axis=-1) > self.config.min_object_motion
        self.pool.insert(trajectories[moved], initial_obs[moved])

    def exploration_goals(self, iteration: int, target_object_starts: np.ndarray, target_goals: np.ndarray,
                          value_fn: ValueFunction, rng: np.random.Generator) -> np.ndarray:
        """Exploration goals [K, 3] for K target tasks (initial object positions [K, 3], target goals [K, 3])."""
        if not self.active:
            return target_goals.copy()
        if len(self.pool) == 0:  # first iteration: nothing achieved yet
            goals = target_goals.copy()
        else:
            if isinstance(self.metric, LearnedDistance):
                self.metric.fit(self.pool.trajectories[:len(self.pool)], rng)
                self.max_dis = self.estimate_max_dis(rng)  # the distance changes as it learns
            elif self.max_dis is None:
                self.max_dis = self.estimate_max_dis(rng)
            trajectories, pool_obs = self.pool.padded(self.config.pool_size)
            bonus = None
            if self.config.frontier_bonus > 0:
                bonus = self.config.frontier_bonus * frontier(
                    trajectories, self.pool.trajectories[:len(self.pool)], self.scene.field,
                    self.config.frontier_neighbours)
            goals, _, _ = match_goals(
                trajectories, pool_obs, target_object_starts, target_goals, metric=self.metric,
                value_fn=value_fn, value_scale=self.max_dis * (1 - self.gamma) / self.config.lipschitz,
                start_distance_weight=self.config.start_distance_weight, point_bonus=bonus)
        if self.config.goal_noise:
            goals = goals.copy()
            goals[:, :2] += rng.normal(0.0, self.scene.distance_threshold, size=(len(goals), 2))
        # Drawn only then, so the authors' goals stay bit for bit (the gripper mode by its value: core reads the scene
        # model, never imports it).
        if self.config.lift_noise > 0 and self.scene.gripper.value == "free":
            field_top = self.scene.field.high[2]
            lifted = goals[:, 2] + np.abs(rng.normal(0.0, self.config.lift_noise, size=len(goals)))
            goals = goals.copy()
            goals[:, 2] = np.minimum(lifted, np.maximum(goals[:, 2], field_top))  # a goal above the top stays
        # The first goals are the targets themselves: checking them would stop at once (the authors skip it too).
        if self.stop_fraction is not None and len(self.pool) > 0:
            fresh = self.scene.goal.sample(rng, self.config.stop_check_targets)
            self.last_close_fraction = close_fraction(goals, fresh, self.scene.distance_threshold)
            if self.last_close_fraction > self.stop_fraction:
                self.stopped_at = iteration  # from the next iteration on: plain HER on the target goals
        return goals

    def state_dict(self) -> dict[str, np.ndarray]:
        learned = self.metric.state_dict() if isinstance(self.metric, LearnedDistance) else {}
        return {**{f"pool.{k}": v for k, v in self.pool.state_dict().items()},
                **{f"metric.{k}": v for k, v in learned.items()},
                "stopped_at": np.array(-1 if self.stopped_at is None else self.stopped_at),
                "max_dis": np.array(np.nan if self.max_dis is None else self.max_dis)}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.pool.load_state_dict({k[5:]: v for k, v in state.items() if k.startswith("pool.")})
        if isinstance(self.metric, LearnedDistance):
            self.metric.load_state_dict({k[7:]: v for k, v in state.items() if k.startswith("metric.")})
        stopped_at = int(state["stopped_at"])
        self.stopped_at = None if stopped_at < 0 else stopped_at
        max_dis = float(state["max_dis"])
        self.max_dis = None if np.isnan(max_dis) else max_dis


def make_metric(scene: Scene, method: Method, config: CurriculumConfig, seed: int = 0) -> Metric:
    if method is Method.HGG:
        return EuclideanMetric()
    if method is Method.LDHGG:
        return LearnedDistance(config.learned_distance, seed)  # reads nothing of the scene
    graph = ObstacleGraph(scene, shape=config.graph_shape or scene.graph_shape, margin=config.graph_margin,
                          out_of_field=config.out_of_field, neighbourhood=config.graph_neighbourhood)
    metric = LineOfSightGraph(graph) if config.line_of_sight else graph
    metric.prepare_targets()
    return metric
