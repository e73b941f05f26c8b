"""LD-HGG's saved learned distances and `ghgg plot distance`: what is kept, that it is the distance the run used,
that a resumed run keeps the same, and the picture beside the graph's."""

import dataclasses
import json

import numpy as np
import pytest

from ghgg.analysis.distances import agreement, distance_maps, load_distance
from ghgg.cli import main
from ghgg.core.agent import AgentConfig
from ghgg.core.curriculum import CurriculumConfig
from ghgg.core.replay import ReplayConfig
from ghgg.envs.scenes import SCENES
from ghgg.runs.recorder import TrainingRun
from ghgg.training.config import TrainConfig

SCENE = SCENES["FetchPushLabyrinth"].replace(max_episode_steps=10)
CONFIG = TrainConfig(
    scene="FetchPushLabyrinth", method="ldhgg", iterations=3, seed=3, episodes_per_iteration=2, rollout_batch=2,
    updates_per_episode=2, target_update_every=2, warmup_steps=20, eval_episodes=1,
    normalizer_samples_per_episode=8, agent=AgentConfig(hidden_size=8, hidden_layers=1, batch_size=4),
    replay=ReplayConfig(capacity_episodes=3),
    curriculum=CurriculumConfig(pool_size=4, max_dis_samples=10, graph_shape=(14, 19, 3), min_object_motion=0.0),
)


@pytest.fixture(scope="module")
def ldhgg_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("ldhgg") / "run"
    run = TrainingRun.create(CONFIG, run_dir, scene=SCENE)
    run.run(progress=False)
    metric = run.trainer.curriculum.metric
    state = metric.state_dict()
    run.close()
    return run_dir, state


def test_the_first_fitted_and_the_last_learned_distance_are_kept_and_are_the_runs(ldhgg_run):
    run_dir, final_state = ldhgg_run
    # Iteration 1 matches nothing (an empty pool), so its distance is unfitted and not kept.
    assert sorted(p.name for p in (run_dir / "distance").iterdir()) == ["000002.npz", "000003.npz"]
    kept = load_distance(run_dir, 3).state_dict()
    assert kept.keys() == final_state.keys()
    assert all(np.array_equal(kept[key], final_state[key]) for key in kept)
    assert not all(np.array_equal(load_distance(run_dir, 2).state_dict()[key], kept[key]) for key in kept)


def test_a_resumed_run_keeps_the_same_distances(ldhgg_run, tmp_path):
    run_dir, _ = ldhgg_run
    short = TrainingRun.create(dataclasses.replace(CONFIG, iterations=2), tmp_path / "run", scene=SCENE)
    short.run(progress=False)
    short.close()
    resumed = TrainingRun.resume(tmp_path / "run", iterations=3)
    resumed.run(progress=False)
    resumed.close()
    for iteration in (2, 3):
        ours, theirs = (load_distance(d, iteration).state_dict() for d in (tmp_path / "run", run_dir))
        assert all(np.array_equal(ours[key], theirs[key]) for key in ours)


def test_the_maps_are_the_learned_distance_from_the_start_and_the_graphs(ldhgg_run):
    run_dir, _ = ldhgg_run
    maps = distance_maps(run_dir)
    assert maps["iterations"] == [2, 3]
    start = np.asarray(SCENE.object_start.center)
    assert maps["start"].tolist() == start.tolist()
    learned = maps["learned"][3]
    grid = np.stack([*np.meshgrid(maps["xs"], maps["ys"]), np.full_like(learned, start[2])], axis=-1)
    expected = load_distance(run_dir, 3).distance(grid[5:7, 9:11], start[None])[..., 0]
    np.testing.assert_allclose(learned[5:7, 9:11], expected, rtol=1e-6)
    graph = maps["graph"]
    nearest = np.unravel_index(np.nanargmin(graph), graph.shape)  # the graph is 0 next to the start
    assert np.hypot(maps["xs"][nearest[1]] - start[0], maps["ys"][nearest[0]] - start[1]) < 0.05
    assert np.isnan(graph).any()  # inside the walls
    assert agreement(graph, graph) == pytest.approx(1.0) and -1.0 <= agreement(learned, graph) <= 1.0
    corner = np.array([maps["xs"][0], maps["ys"][0], start[2]])
    assert maps["straight"][0, 0] == pytest.approx(np.linalg.norm(corner - start))
    # the walls bend paths, so the straight line orders the layer's points less like the graph than the graph does
    assert agreement(maps["straight"], graph) < 1.0 - 1e-3


def test_the_side_view_is_the_y_z_plane_through_the_start_and_a_bad_view_is_refused(ldhgg_run, tmp_path):
    run_dir, _ = ldhgg_run
    maps = distance_maps(run_dir, [3], view="side")
    start = np.asarray(SCENE.object_start.center)
    field = SCENE.field
    assert maps["view"] == "side" and maps["xs"][[0, -1]].tolist() == [field.low[1], field.high[1]]
    assert maps["ys"][[0, -1]].tolist() == [field.low[2], field.high[2]]  # heights, not x
    top_corner = np.array([start[0], maps["xs"][0], maps["ys"][-1]])
    assert maps["straight"][-1, 0] == pytest.approx(np.linalg.norm(top_corner - start))
    grid = np.stack(np.broadcast_arrays(start[0], *np.meshgrid(maps["xs"], maps["ys"])), axis=-1)
    expected = load_distance(run_dir, 3).distance(grid[::40, ::40], start[None])[..., 0]
    np.testing.assert_allclose(maps["learned"][3][::40, ::40], expected, rtol=1e-6)
    assert main(["plot", "distance", str(run_dir), "--view", "side", "--out", str(tmp_path / "side.png")]) == 0
    assert (tmp_path / "side.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match=r"--view: expected one of \['front', 'side', 'top'\], found 'up'"):
        distance_maps(run_dir, [3], view="up")


def test_ghgg_plot_distance_draws_and_says_what_it_drew(ldhgg_run, tmp_path, capsys):
    run_dir, _ = ldhgg_run
    out = tmp_path / "distance.png"
    assert main(["plot", "distance", str(run_dir), "--iterations", "3", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert result["iterations"] == [3] and set(result["agreement_with_graph"]) == {"3"}
    assert 0.0 < result["straight_line_agreement_with_graph"] < 1.0
    assert captured.err == f"wrote {out}\n" and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ghgg_plot_distance_names_what_is_missing(ldhgg_run, tmp_path, capsys):
    run_dir, _ = ldhgg_run
    assert main(["plot", "distance", str(run_dir), "--iterations", "5", "--out", str(tmp_path / "x.png")]) == 2
    assert "--iterations: [5] not saved; " in capsys.readouterr().err
    her = tmp_path / "her"
    TrainingRun.create(dataclasses.replace(CONFIG, method="her", iterations=1), her, scene=SCENE).close()
    assert main(["plot", "distance", str(her), "--out", str(tmp_path / "y.png")]) == 2
    assert "a her run has no learned distance" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "y.png").exists()
