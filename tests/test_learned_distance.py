"""ghgg.core.learned_distance: path lengths, a metric fitted to trajectories around a wall, bit-exact resume."""

from __future__ import annotations

import numpy as np
import pytest

from ghgg.core.learned_distance import LearnedDistance, LearnedDistanceConfig, path_lengths

SMALL = LearnedDistanceConfig(hidden_size=64, updates=50, batch_size=256)


def u_trajectories(rng: np.random.Generator, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Segments of 101 points of a U around a wall (up x = 0, across y = 0.3, down x = 0.3), each way round; and
    the U itself [301, 3]: its ends are 0.3 m apart in a straight line and 0.9 m along the U."""
    s = np.linspace(0.0, 3.0, 301)[:, None]
    corner = np.where(s < 1, np.c_[0 * s, s], np.where(s < 2, np.c_[s - 1, 0 * s + 1], np.c_[0 * s + 1, 3 - s]))
    u = np.c_[0.3 * corner, np.full(len(s), 0.42)]
    starts = rng.integers(0, 200, size=n)
    segments = np.stack([u[a:a + 101] for a in starts])
    backwards = rng.random(n) < 0.5
    segments[backwards] = segments[backwards, ::-1]
    return segments.astype(np.float32), u


def test_path_lengths_add_up_the_steps():
    trajectory = np.array([[[0, 0, 0], [0.3, 0.4, 0], [0.3, 0.4, 0], [0.3, 0.4, 1.0]]])
    np.testing.assert_allclose(path_lengths(trajectory), [[0.0, 0.5, 0.5, 1.5]])


def test_the_fitted_distance_goes_round_the_wall_not_through_it():
    rng = np.random.default_rng(0)
    trajectories, u = u_trajectories(rng)
    distance = LearnedDistance(SMALL, seed=0)
    for _ in range(20):
        distance.fit(trajectories, rng)
    ends = distance.distance(u[:1], u[-1:])[0, 0]
    assert ends > 2 * np.linalg.norm(u[0] - u[-1]), ends  # 0.3 m straight; no trajectory went that way
    along = distance.distance(u[0], u[::30])  # from one end, at every tenth of the U
    assert np.all(np.diff(along) > 0), along.round(3)  # farther at every step along the U
    assert distance.distance(np.zeros((2, 5, 3)), u[:3]).shape == (2, 5, 3)


def test_a_restored_distance_fits_on_as_the_uninterrupted_one():
    trajectories, _ = u_trajectories(np.random.default_rng(1), n=50)
    uninterrupted, rng = LearnedDistance(SMALL, seed=3), np.random.default_rng(2)
    for _ in range(3):
        uninterrupted.fit(trajectories, rng)
    first, rng_again = LearnedDistance(SMALL, seed=3), np.random.default_rng(2)
    first.fit(trajectories, rng_again)
    saved = {k: v.copy() for k, v in first.state_dict().items()}
    resumed = LearnedDistance(SMALL, seed=99)  # another initialisation, overwritten by the saved state
    resumed.load_state_dict(saved)
    for _ in range(2):
        resumed.fit(trajectories, rng_again)
    for key, value in uninterrupted.state_dict().items():
        np.testing.assert_array_equal(resumed.state_dict()[key], value, err_msg=key)
    with pytest.raises(ValueError, match="learned distance: expected"):
        resumed.load_state_dict({k: v for k, v in saved.items() if k != "leaf_000"})
