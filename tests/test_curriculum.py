import itertools

import numpy as np
import pytest

from ghgg.core.curriculum import (
    CurriculumConfig,
    EuclideanMetric,
    GoalCurriculum,
    Method,
    TrajectoryPool,
    close_fraction,
    frontier,
    match_goals,
)
from ghgg.envs.scenes import SCENES, GoalDistribution


def zero_value(obs, goals):
    return np.zeros(len(goals))


def brute_force_assignment(cost):
    """Minimum total cost over every injective map targets -> pool entries."""
    n_pool, n_targets = cost.shape
    return min(sum(cost[rows[j], j] for j in range(n_targets))
               for rows in itertools.permutations(range(n_pool), n_targets))


@pytest.mark.parametrize("seed", range(5))
def test_matching_is_optimal_and_uses_distinct_trajectories(seed):
    rng = np.random.default_rng(seed)
    trajectories = rng.uniform(0, 1, size=(6, 5, 3)).astype(np.float32)
    obs = rng.normal(size=(6, 25)).astype(np.float32)
    targets = rng.uniform(0, 1, size=(4, 3))
    starts = rng.uniform(0, 1, size=(4, 3))
    values = rng.uniform(-50, 0, size=(6, 5))
    lookup = {tuple(np.round(t, 6)): v for t, v in zip(trajectories.reshape(-1, 3), values.reshape(-1))}

    def value_fn(o, g):
        return np.array([lookup[tuple(np.round(p, 6))] for p in g])

    goals, matched, cost = match_goals(trajectories, obs, starts, targets, metric=EuclideanMetric(),
                                       value_fn=value_fn, value_scale=0.01, start_distance_weight=3.0)
    assert len(set(matched.tolist())) == len(targets)
    # The full cost matrix, computed the slow way from the formula.
    full = np.empty((6, 4))
    for i, j in itertools.product(range(6), range(4)):
        point = np.linalg.norm(trajectories[i] - targets[j], axis=1) - 0.01 * values[i]
        full[i, j] = 3.0 * np.linalg.norm(trajectories[i, 0] - starts[j]) + point.min()
        if matched[j] == i:
            np.testing.assert_allclose(goals[j], trajectories[i, np.argmin(point)], atol=1e-6)
    assert cost.sum() == pytest.approx(brute_force_assignment(full), rel=1e-5)


class WallMetric:
    """Distance around a wall at y = 0.5 spanning x < 0.8: paths must pass through the gap at x = 0.8."""

    def distance(self, points, targets):
        points = np.asarray(points, float)[..., None, :]
        gap = np.array([0.8, 0.5, 0.0])
        direct = np.linalg.norm(points - targets, axis=-1)
        around = np.linalg.norm(points - gap, axis=-1) + np.linalg.norm(targets - gap, axis=-1)
        crosses = (points[..., 1] > 0.5) != (targets[..., 1] > 0.5)
        return np.where(crosses, around, direct)


def test_graph_metric_goes_around_the_wall_where_euclidean_presses_against_it():
    # One pool trajectory pressed against the wall straight above the target, one that went to the gap.
    pressed = np.linspace([0.2, 0.9, 0.0], [0.2, 0.52, 0.0], 11)
    around = np.linspace([0.2, 0.9, 0.0], [0.8, 0.6, 0.0], 11)
    trajectories = np.stack([pressed, around]).astype(np.float32)
    target = np.array([[0.2, 0.2, 0.0]])
    start = np.array([[0.2, 0.9, 0.0]])
    obs = np.zeros((2, 25), np.float32)
    kwargs = dict(value_fn=zero_value, value_scale=0.0, start_distance_weight=3.0)
    euclid_goal, euclid_match, _ = match_goals(trajectories, obs, start, target, metric=EuclideanMetric(), **kwargs)
    graph_goal, graph_match, _ = match_goals(trajectories, obs, start, target, metric=WallMetric(), **kwargs)
    assert euclid_match[0] == 0 and np.allclose(euclid_goal[0], pressed[-1], atol=1e-6)
    assert graph_match[0] == 1 and np.allclose(graph_goal[0], around[-1], atol=1e-6)


def polyline(*points, n=101):
    """n points evenly spaced along the straight segments through `points` (an achieved trajectory)."""
    points = np.asarray(points, float)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    t = np.linspace(0.0, arc[-1], n)
    return np.stack([np.interp(t, arc, points[:, k]) for k in range(3)], axis=1).astype(np.float32)


@pytest.mark.parametrize("method", [Method.GHGG, Method.HGG])
def test_ghgg_matches_around_the_labyrinth_wall_where_hgg_presses_against_it(method):
    # The real FetchPushLabyrinth metric of each method (G-HGG: the scene's ObstacleGraph, HGG: Euclidean),
    # nothing injected. Two achieved trajectories from the upper pocket: one pushed straight at the goal pocket
    # and stopped by the middle wall (2.5 cm from it), one taken up, right around the right-hand wall and down
    # the corridor. Euclidean: the pressed end is nearer the target (0.24 m vs 0.27 m); through the graph it is
    # much farther (0.89 m, back out of the pocket and around, vs 0.36 m).
    scene = SCENES["FetchPushLabyrinth"]
    z = 0.425
    start = (1.20, 0.90, z)
    pressed = polyline(start, (1.20, 0.80, z))
    around = polyline(start, (1.20, 1.02, z), (1.45, 1.02, z), (1.45, 0.66, z))
    curriculum = GoalCurriculum(scene, method, CurriculumConfig(pool_size=2, goal_noise=False), obs_dim=25,
                                gamma=0.98)
    assert type(curriculum.metric).__name__ == ("ObstacleGraph" if method is Method.GHGG else "EuclideanMetric")
    curriculum.add_trajectories(np.stack([pressed, around]), np.zeros((2, 25), np.float32))

    def value(obs, goals):  # a hand-made critic: the same middling value everywhere, -20 of [-50, 0]
        return np.full(len(goals), -20.0)

    goal = curriculum.exploration_goals(2, np.array([start]), np.array([[1.20, 0.56, 0.40]]), value,
                                        np.random.default_rng(0))[0]
    if method is Method.GHGG:
        assert any(np.allclose(goal, point) for point in around) and goal[0] > 1.35 and goal[1] < 0.75, goal
    else:
        assert np.allclose(goal, pressed[-1]), goal  # pressed against the wall, right above the target


def test_pool_keeps_only_moved_trajectories_and_pads_by_cycling():
    scene = SCENES["FetchPushLabyrinth"]
    curriculum = GoalCurriculum(scene, Method.HGG, CurriculumConfig(pool_size=4), obs_dim=25, gamma=0.98)
    trajectories = np.zeros((3, 101, 3), np.float32)
    trajectories[0, -1, 0] = 0.02  # moved 2 cm
    trajectories[1, -1, 0] = 0.005  # moved 5 mm: stays out
    trajectories[2, 50:, 1] = 0.5
    curriculum.add_trajectories(trajectories, np.arange(3)[:, None] * np.ones((3, 25), np.float32))
    assert len(curriculum.pool) == 2
    padded, obs = curriculum.pool.padded(5)
    assert padded.shape == (5, 101, 3) and np.array_equal(obs[:, 0], [0, 2, 0, 2, 0])


def test_pool_is_a_ring_buffer():
    pool = TrajectoryPool(capacity=3, horizon=2, obs_dim=1)
    pool.insert(np.arange(5)[:, None, None] * np.ones((5, 3, 3)), np.arange(5)[:, None] * 1.0)
    assert len(pool) == 3 and sorted(pool.initial_obs[:, 0]) == [2, 3, 4]


def test_first_iteration_uses_target_goals_with_noise_on_x_and_y():
    scene = SCENES["FetchPushLabyrinth"]
    curriculum = GoalCurriculum(scene, Method.HGG, CurriculumConfig(), obs_dim=25, gamma=0.98)
    rng = np.random.default_rng(0)
    targets = scene.goal.sample(rng, 400)
    goals = curriculum.exploration_goals(1, scene.sample_object_starts(rng, 400), targets, zero_value, rng)
    noise = goals - targets
    assert np.all(noise[:, 2] == 0)
    assert np.std(noise[:, :2]) == pytest.approx(scene.distance_threshold, rel=0.1)


@pytest.mark.parametrize("scene_name, lifts", [("FetchPickNoObstacle", True), ("FetchPushLabyrinth", False)])
def test_lift_noise_raises_goals_up_to_the_field_top_only_where_the_fingers_are_free(scene_name, lifts):
    scene = SCENES[scene_name]
    rng = np.random.default_rng(3)
    starts, targets = scene.sample_object_starts(rng, 400), scene.goal.sample(rng, 400)
    goals = {}
    for lift in (0.0, 0.05):
        curriculum = GoalCurriculum(scene, Method.HGG, CurriculumConfig(lift_noise=lift), obs_dim=25, gamma=0.98)
        goals[lift] = curriculum.exploration_goals(1, starts, targets, zero_value, np.random.default_rng(0))
    plain, lifted = goals[0.0], goals[0.05]
    assert np.array_equal(lifted[:, :2], plain[:, :2])  # the authors' x-y noise is drawn first, as without the lift
    rise = lifted[:, 2] - plain[:, 2]
    if not lifts:  # a pushed block cannot rise: the goals are the authors'
        assert np.array_equal(lifted, plain)
        return
    top = scene.field.high[2]
    assert np.all(rise >= 0) and np.all(lifted[:, 2] <= max(top, plain[:, 2].max()))
    # FetchPickNoObstacle's targets are at 0.70 m, 2σ under the top: |N(0, σ²)| is clipped there in 4.6 % of goals,
    # and below it has the mean σ·sqrt(2/π)·(1 - e^-2) / 0.954 = 0.036 m
    unclipped = lifted[:, 2] < top
    assert np.mean(rise[unclipped]) == pytest.approx(0.05 * np.sqrt(2 / np.pi) * (1 - np.exp(-2)) / 0.954, rel=0.15)
    assert 0.01 < np.mean(~unclipped) < 0.1


def test_her_returns_the_target_goals_unchanged():
    scene = SCENES["FetchPushLabyrinth"]
    curriculum = GoalCurriculum(scene, Method.HER, CurriculumConfig(), obs_dim=25, gamma=0.98)
    targets = scene.goal.sample(np.random.default_rng(0), 50)
    assert np.array_equal(curriculum.exploration_goals(1, targets, targets, zero_value, np.random.default_rng(1)),
                          targets)


def test_close_fraction_counts_goals_within_the_threshold_of_any_target():
    targets = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    goals = np.array([[0.04, 0, 0], [0.96, 0, 0], [0.5, 0, 0], [1.06, 0, 0]])
    assert close_fraction(goals, targets, 0.05) == 0.5


@pytest.mark.parametrize("close_goals, fires", [(15, False), (16, True)])
def test_stop_condition_fires_exactly_when_the_close_fraction_passes_delta(close_goals, fires):
    # A point-goal scene: every fresh target is the same point, so the close fraction is exact.
    scene = SCENES["FetchPushLabyrinth"].replace(goal=GoalDistribution(points=((1.2, 0.56, 0.4),)))
    config = CurriculumConfig(stop_fraction=0.3, goal_noise=False, pool_size=50)  # no padding copies
    curriculum = GoalCurriculum(scene, Method.GHGG, config, obs_dim=25, gamma=0.98, metric=EuclideanMetric())
    trajectories = np.zeros((50, 101, 3), np.float32)
    trajectories[:, :, :] = [1.45, 0.94, 0.425]  # far from the goal
    trajectories[:close_goals, -1] = [1.2, 0.56, 0.4]  # 0.3 · 50 = 15 goals reach the target
    trajectories[:, 0] = [1.2, 0.94, 0.425]
    curriculum.pool.insert(trajectories, np.zeros((50, 25), np.float32))
    targets = np.tile([1.2, 0.56, 0.4], (50, 1))
    starts = np.tile([1.2, 0.94, 0.425], (50, 1))
    rng = np.random.default_rng(0)
    curriculum.max_dis = 0.5
    goals = curriculum.exploration_goals(7, starts, targets, zero_value, rng)
    # Without noise the goals are exactly the matched points: the trajectories' ends where they reached the
    # target, else their nearest point to it (the start).
    at_target = np.all(goals == np.float32([1.2, 0.56, 0.4]), axis=1)
    assert at_target.sum() == close_goals and np.all(goals[~at_target] == np.float32([1.2, 0.94, 0.425]))
    assert curriculum.last_close_fraction == close_goals / 50
    assert (curriculum.stopped_at == 7) is fires
    following = curriculum.exploration_goals(8, starts, targets, zero_value, rng)
    if fires:  # from then on: the target goals, for good
        assert np.array_equal(following, targets) and curriculum.stopped_at == 7
    else:  # still matching
        assert np.array_equal(following, goals) and curriculum.stopped_at is None


@pytest.mark.parametrize("method, configured, expected", [
    (Method.GHGG, None, 0.9), (Method.HGG, None, 0.9),  # the scene's, for both: the authors ran HGG with the stop
    (Method.HGG, 0.6, 0.6), (Method.HER, None, None), (Method.HER, 0.6, None)])
def test_stop_fraction_is_the_scenes_for_hgg_and_g_hgg_and_none_for_her(method, configured, expected):
    scene = SCENES["FetchPickAndThrow"]  # δ_stop 0.9
    curriculum = GoalCurriculum(scene, method, CurriculumConfig(stop_fraction=configured), obs_dim=25, gamma=0.98,
                                metric=EuclideanMetric())
    assert curriculum.stop_fraction == expected


def test_stop_fraction_one_never_stops():
    scene = SCENES["FetchPushLabyrinth"].replace(goal=GoalDistribution(points=((1.2, 0.56, 0.4),)))
    config = CurriculumConfig(stop_fraction=1.0, goal_noise=False, pool_size=50)
    curriculum = GoalCurriculum(scene, Method.HGG, config, obs_dim=25, gamma=0.98, metric=EuclideanMetric())
    trajectories = np.tile(np.float32([1.2, 0.56, 0.4]), (50, 101, 1))  # every trajectory at the target
    curriculum.pool.insert(trajectories, np.zeros((50, 25), np.float32))
    curriculum.max_dis = 0.5
    targets, starts = np.tile([1.2, 0.56, 0.4], (50, 1)), np.tile([1.2, 0.94, 0.425], (50, 1))
    curriculum.exploration_goals(7, starts, targets, zero_value, np.random.default_rng(0))
    assert curriculum.last_close_fraction == 1.0 and curriculum.stopped_at is None


def test_state_dict_round_trip():
    scene = SCENES["FetchPushLabyrinth"]
    curriculum = GoalCurriculum(scene, Method.HGG, CurriculumConfig(pool_size=8), obs_dim=25, gamma=0.98)
    trajectories = np.random.default_rng(0).uniform(size=(5, 101, 3)).astype(np.float32)
    curriculum.add_trajectories(trajectories, np.ones((5, 25), np.float32))
    curriculum.stopped_at, curriculum.max_dis = 12, 0.7
    other = GoalCurriculum(scene, Method.HGG, CurriculumConfig(pool_size=8), obs_dim=25, gamma=0.98)
    other.load_state_dict(curriculum.state_dict())
    assert other.stopped_at == 12 and other.max_dis == 0.7 and len(other.pool) == len(curriculum.pool)
    assert np.array_equal(other.pool.trajectories, curriculum.pool.trajectories)


def test_config_and_method_errors_name_the_field():
    with pytest.raises(ValueError, match="stop_fraction"):
        CurriculumConfig(stop_fraction=1.5)
    with pytest.raises(ValueError, match=r"curriculum\.lift_noise.*curriculum\.lift_noise=0"):
        CurriculumConfig(lift_noise=-0.01)
    with pytest.raises(ValueError, match=r"curriculum\.frontier_bonus.*curriculum\.frontier_bonus=0"):
        CurriculumConfig(frontier_bonus=-1)
    with pytest.raises(ValueError, match=r"curriculum\.frontier_neighbours"):
        CurriculumConfig(frontier_neighbours=0)
    with pytest.raises(ValueError, match="method: expected one of"):
        Method.parse("hgg2")


def test_stop_condition_is_not_checked_on_the_target_goals_of_the_first_iteration():
    scene = SCENES["FetchPushLabyrinth"]
    curriculum = GoalCurriculum(scene, Method.GHGG, CurriculumConfig(), obs_dim=25, gamma=0.98,
                                metric=EuclideanMetric())
    rng = np.random.default_rng(0)
    targets = scene.goal.sample(rng, 50)
    curriculum.exploration_goals(1, scene.sample_object_starts(rng, 50), targets, zero_value, rng)
    assert curriculum.active and curriculum.stopped_at is None


def crowd_and_outliers(scene, rng):
    """A pool of 40 trajectories [40, T+1, 3] resting near the object start, but for one point raised 15 cm in the
    field and one fallen below the table (out of the field)."""
    start = np.asarray(scene.object_start.center)
    trajectories = (start + rng.normal(0, 0.005, size=(40, scene.max_episode_steps + 1, 3))).astype(np.float32)
    trajectories[3, 10] = start + [0.0, 0.0, 0.15]  # raised, inside the field
    trajectories[7, 10] = start + [0.0, 0.0, -0.15]  # fallen off the table
    return trajectories


def test_the_frontier_is_large_at_rarely_reached_points_of_the_field_and_zero_outside():
    scene = SCENES["FetchPickObstacle"]
    trajectories = crowd_and_outliers(scene, np.random.default_rng(0))
    gap = frontier(trajectories, trajectories, scene.field, neighbours=3)
    assert gap.shape == trajectories.shape[:2]
    assert gap[7, 10] == 0.0  # out of the field
    assert gap[3, 10] > 0.1 and gap[3, 10] == gap.max()  # 15 cm from the crowd
    assert np.median(gap) < 0.02


def test_a_frontier_bonus_asks_for_the_rarely_reached_point_and_none_keeps_hggs_goals():
    scene = SCENES["FetchPickObstacle"]
    trajectories = crowd_and_outliers(scene, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    starts, targets = scene.sample_object_starts(rng, 5), scene.goal.sample(rng, 5)
    goals = {}
    for bonus in (0.0, 4.0):
        config = CurriculumConfig(pool_size=40, min_object_motion=0.0, goal_noise=False, frontier_bonus=bonus,
                                  frontier_neighbours=3, stop_fraction=1.0)
        curriculum = GoalCurriculum(scene, Method.HGG, config, obs_dim=25, gamma=0.98)
        curriculum.add_trajectories(trajectories, np.ones((40, 25), np.float32))
        goals[bonus] = curriculum.exploration_goals(2, starts, targets, zero_value, np.random.default_rng(0))
    raised = scene.object_start.center[2] + 0.1
    assert not np.any(goals[0.0][:, 2] > raised)  # HGG's Euclidean cost: a resting point nearer the targets
    assert np.sum(goals[4.0][:, 2] > raised) == 1  # the one raised point, once (distinct trajectories)
    assert not np.any(goals[4.0][:, 2] < scene.object_start.center[2] - 0.1)  # never the fall
