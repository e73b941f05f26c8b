"""Run pictures: the exploration-goal figure and the learning curves, checked on what they draw."""

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from matplotlib.colors import to_hex

from ghgg.analysis import plots, summary
from ghgg.cli import main
from ghgg.core.curriculum import Method

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
K = 4  # episodes per iteration in fake_run's goal files (tests/conftest.py's FAKE_RUN_EPISODES)


def step(at, n, low=0.0, high=1.0):
    return [high if i >= at else low for i in range(1, n + 1)]


@pytest.fixture
def curve_runs(fake_run, tmp_path):
    """Labyrinth: G-HGG 3 seeds (median 0 / 0.1 / 1 with a step at 7, one seed shorter), HGG 2 seeds, HER 1 seed;
    FetchPickObstacle: G-HGG 1 seed."""
    return [
        fake_run(tmp_path, "ghgg-s2", [0.1] * 15, seed=2),
        fake_run(tmp_path, "ghgg-s0", step(5, 20), seed=0),
        fake_run(tmp_path, "ghgg-s1", step(7, 20), seed=1),
        fake_run(tmp_path, "hgg-s0", [0.2] * 20, method="hgg", seed=0),
        fake_run(tmp_path, "hgg-s1", [0.4] * 20, method="hgg", seed=1),
        fake_run(tmp_path, "her-s0", [0.0] * 20, method="her", seed=0),
        fake_run(tmp_path, "obstacle", step(3, 12), scene="FetchPickObstacle", seed=3),
    ]


def _lines(ax):
    return {line.get_label(): line for line in ax.get_lines() if not line.get_label().startswith("_")}


# ------------------------------------------------------------------------------------------------- goals

def test_goals_data_colours_the_iterations_up_to_the_stop(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 10, stop=6, goals=True, seed=5)
    data = plots.goals_data(run)
    assert data["stop_iteration"] == 6 and data["last_iteration"] == 10
    assert data["method"] is Method.GHGG and data["seed"] == 5 and data["scene"].name == "FetchPushLabyrinth"
    assert data["iterations"].tolist() == list(range(1, 11))
    assert data["exploration_iteration"].tolist() == [i for i in range(1, 7) for _ in range(K)]
    assert data["exploration_goals"][:, 0] == pytest.approx(1.1 + 0.01 * data["exploration_iteration"])
    assert data["target_goals"].shape == (10 * K, 3)


def test_goals_data_every_keeps_the_stop_and_the_last_iteration(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 10, stop=6, goals=True)
    data = plots.goals_data(run, every=3)
    assert data["iterations"].tolist() == [1, 4, 6, 7, 10]
    assert sorted(set(data["exploration_iteration"].tolist())) == [1, 4, 6]
    with pytest.raises(ValueError, match="every"):
        plots.goals_data(run, every=0)


def test_goals_data_reads_the_stop_from_the_goal_files_without_progress(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 8, stop=3, goals=True, progress=False)
    assert plots.goals_data(run)["stop_iteration"] == 3


def test_her_has_no_stop_and_all_its_goals_are_drawn(fake_run, tmp_path):
    run = fake_run(tmp_path, "her", [0.0] * 5, method="her", goals=True)
    data = plots.goals_data(run)
    assert data["stop_iteration"] == 0 and len(data["exploration_goals"]) == 5 * K
    assert "HER: the exploration goals are the target goals" in plots.goals_figure(run).get_suptitle()


def test_goals_figure_draws_the_goals_coloured_by_iteration(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 10, stop=6, goals=True, seed=5)
    figure = plots.goals_figure(run)
    title = figure.get_suptitle()
    assert "FetchPushLabyrinth" in title and "G-HGG" in title and "seed 5" in title
    assert "stop condition fired at iteration 6" in title and "7–10" in title
    ax = figure.axes[0]
    coloured = [c for c in ax.collections if isinstance(c, PathCollection) and c.get_array() is not None]
    assert len(coloured) == 1
    assert coloured[0].get_array().tolist() == [i for i in range(1, 7) for _ in range(K)]
    assert np.asarray(coloured[0].get_offsets())[:, 0] == pytest.approx(1.1 + 0.01 * np.repeat(np.arange(1, 7), K))
    assert any(a.get_ylabel() == "iteration" for a in figure.axes[1:])  # the colour bar


def test_the_side_view_draws_the_goals_heights(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 3, goals=True)
    ax = plots.goals_figure(run, view="side").axes[0]
    coloured = next(c for c in ax.collections if isinstance(c, PathCollection) and c.get_array() is not None)
    goals = plots.goals_data(run)["exploration_goals"]
    np.testing.assert_allclose(np.asarray(coloured.get_offsets()), goals[:, [1, 2]], rtol=1e-6)
    assert ax.get_xlabel().startswith("y") and ax.get_ylabel().startswith("z")


def test_goals_figure_of_a_run_whose_stop_never_fired(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 4, method="hgg", goals=True)
    assert "the stop condition has not fired" in plots.goals_figure(run).get_suptitle()


def test_plot_goals_writes_a_png(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 10, stop=6, goals=True)
    path = plots.plot_goals(run, tmp_path / "pictures" / "goals.png", every=2)
    assert path.read_bytes()[:8] == PNG_SIGNATURE and path.stat().st_size > 20_000


def test_plot_goals_without_goal_files_says_so(fake_run, tmp_path):
    run = fake_run(tmp_path, "run", [0.0] * 3)
    with pytest.raises(FileNotFoundError, match="goals"):
        plots.plot_goals(run, tmp_path / "goals.png")


# ------------------------------------------------------------------------------------------------ curves

def test_curves_figure_groups_runs_by_scene_and_method(curve_runs):
    figure = plots.curves_figure(curve_runs, paper=False)
    panels = [ax for ax in figure.axes if ax.get_visible() and ax.get_title()]
    assert [ax.get_title() for ax in panels] == ["FetchPushLabyrinth", "FetchPickObstacle"]
    lines = _lines(panels[0])
    assert list(lines) == ["G-HGG, 3 seeds (to it. 15, the shortest run)", "HGG, 2 seeds", "HER, 1 seed"]
    ghgg = lines["G-HGG, 3 seeds (to it. 15, the shortest run)"]
    assert ghgg.get_xdata().tolist() == list(range(1, 16))
    median = np.array([0.0] * 4 + [0.1] * 2 + [1.0] * 9)
    assert ghgg.get_ydata() == pytest.approx(summary.moving_average(median, 5))
    assert lines["HGG, 2 seeds"].get_ydata() == pytest.approx([0.3] * 20)  # median of 0.2 and 0.4
    for label, method in (("G-HGG", "ghgg"), ("HGG", "hgg"), ("HER", "her")):
        line = next(v for k, v in lines.items() if k.startswith(label + ","))
        assert to_hex(line.get_color()) == plots.METHOD_COLORS[method]
    assert list(_lines(panels[1])) == ["G-HGG, 1 seed"]
    assert panels[0].get_xlim() == (0, 20)
    assert "cut to the iterations all of them completed" in figure.get_suptitle()
    assert not any("paper" in k for k in lines)


def test_curves_figure_overlays_the_paper_dashed_up_to_the_runs_length(curve_runs):
    figure = plots.curves_figure(curve_runs, smooth=1)
    lines = _lines(figure.axes[0])
    paper = lines["G-HGG, paper (5 runs)"]
    assert paper.get_linestyle() == "--"
    assert paper.get_xdata().tolist() == list(range(1, 21))
    assert paper.get_ydata() == pytest.approx(summary.paper_curve("FetchPushLabyrinth", "ghgg")["median"][:20])
    assert {"HGG, paper (5 runs)", "HER, paper (5 runs)"} <= set(lines)
    ours = lines["G-HGG, 3 seeds (to it. 15, the shortest run)"]
    assert ours.get_ydata().tolist() == [0.0] * 4 + [0.1] * 2 + [1.0] * 9  # smooth=1: the raw median
    assert "not smoothed" in figure.get_suptitle()


def test_curves_of_another_recipe_are_their_own_line_beside_the_paper_recipe_and_the_paper_once(fake_run,
                                                                                              tmp_path):
    paper = [fake_run(tmp_path, f"paper-s{seed}", [0.0] * 10 + [1.0] * 10, seed=seed) for seed in (0, 1)]
    plus = [fake_run(tmp_path, f"plus-s{seed}", [1.0] * 20, seed=seed, preset="plus") for seed in (0, 1)]
    lines = _lines(plots.curves_figure(paper + plus, smooth=1).axes[0])
    assert lines["G-HGG, 2 seeds"].get_ydata().tolist() == [0.0] * 10 + [1.0] * 10
    assert lines["G-HGG, plus, 2 seeds"].get_ydata().tolist() == [1.0] * 20
    assert to_hex(lines["G-HGG, plus, 2 seeds"].get_color()) != plots.METHOD_COLORS["ghgg"]
    assert [k for k in lines if "paper" in k] == ["G-HGG, paper (5 runs)"]


def test_plot_curves_writes_a_png(curve_runs, tmp_path):
    path = plots.plot_curves(curve_runs, tmp_path / "curves.png")
    assert path.read_bytes()[:8] == PNG_SIGNATURE and path.stat().st_size > 20_000


def test_cli_goals_and_curves(fake_run, curve_runs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the default picture goes under out/ here
    run = fake_run(tmp_path, "with-goals", [0.0] * 5, stop=2, goals=True)
    assert main(["plot", "goals", str(run)]) == 0
    assert (tmp_path / "out" / "goals" / "with-goals.png").read_bytes()[:8] == PNG_SIGNATURE
    assert main(["plot", "goals", str(run), "--out", str(tmp_path / "g.png"), "--every", "2"]) == 0
    assert (tmp_path / "g.png").is_file()
    assert main(["plot", "goals", str(run), "--out", str(tmp_path / "side.png"), "--view", "side"]) == 0
    assert (tmp_path / "side.png").read_bytes()[:8] == PNG_SIGNATURE
    assert main(["plot", "curves", str(run), "--view", "side"]) == 2
    out = tmp_path / "c.png"
    assert main(["plot", "curves", *map(str, curve_runs[:3]), "--out", str(out), "--no-paper", "--smooth", "3"]) == 0
    assert out.read_bytes()[:8] == PNG_SIGNATURE
    assert f"wrote {out}" in capsys.readouterr().err.splitlines()
