"""Scene and graph pictures: every scene draws, files are real PNGs (fast, Agg canvas, no pyplot)."""

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ghgg.analysis import plots
from ghgg.cli import main
from ghgg.envs.scenes import SCENES, SHOULDER_XY, GripperWeld, gripper_reach

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", sorted(SCENES))
def test_draw_scene_runs_for_every_scene_and_view(name, tmp_path):
    figure = Figure(figsize=(4, 3))
    axes = figure.subplots(1, 3)
    for ax, view in zip(axes, plots.VIEWS):
        handles = plots.draw_scene(ax, SCENES[name], view=view, legend=view == "top")
        assert handles and ax.get_aspect() == 1.0
    path = tmp_path / f"{name}.png"
    figure.savefig(path, dpi=40)
    assert path.read_bytes()[:8] == PNG_SIGNATURE and path.stat().st_size > 2_000


def test_top_view_shows_the_whole_field():
    figure = Figure()
    ax = figure.subplots()
    scene = SCENES["FetchPickAndThrow"]
    plots.draw_scene(ax, scene)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < scene.field.low[0] and x1 > scene.field.high[0]
    assert y0 < scene.field.low[1] and y1 > scene.field.high[1]


def reach_circles(ax):
    return [p for p in ax.patches if isinstance(p, Circle) and tuple(p.center) == SHOULDER_XY]


@pytest.mark.parametrize("weld", list(GripperWeld))
def test_top_view_draws_the_arms_reach_of_the_scenes_weld_where_it_crosses_the_view(weld):
    throw = SCENES["FetchPickAndThrow"].replace(gripper_weld=weld)
    figure, axes, handles = plots.scene_figure(throw)  # the legend's handles are the top view's
    [circle] = reach_circles(axes["top"])
    assert circle.radius == pytest.approx(gripper_reach(0.425, weld))
    # With 2.x's weld the first bin wall (from x 1.55) lies beyond the reach; with this MuJoCo's, only the far row.
    wall_corner = np.subtract((1.55, 0.40), SHOULDER_XY)
    assert (np.linalg.norm(wall_corner) > circle.radius) == (weld is GripperWeld.MUJOCO2)
    labels = [h.get_label() for h in handles]
    assert labels[-1].startswith("arm's reach at the table")
    assert ("mujoco2" in labels[-1]) == (weld is GripperWeld.MUJOCO2)
    assert not reach_circles(axes["front"]) and not reach_circles(axes["side"])
    # On the main table alone the reach passes beyond the view: nothing drawn, nothing in the legend.
    figure, axes, handles = plots.scene_figure(SCENES["FetchPushLabyrinth"])
    assert not reach_circles(axes["top"]) and not any("reach" in h.get_label() for h in handles)


def test_plot_scene_writes_a_png(tmp_path):
    path = plots.plot_scene(SCENES["FetchPushLabyrinth"], tmp_path / "sub" / "scene.png")
    assert path.read_bytes()[:8] == PNG_SIGNATURE and path.stat().st_size > 10_000


def test_describe_graph_returns_stats_and_draws_the_path(tmp_path):
    result = plots.describe_graph(SCENES["FetchPushLabyrinth"], tmp_path / "graph.png")
    assert result["graph_distance"] == pytest.approx(0.86, abs=0.03)
    scene = SCENES["FetchPushLabyrinth"]
    expected = np.linalg.norm(np.subtract(scene.object_start.center, scene.goal.box.center))
    assert result["euclidean_distance"] == pytest.approx(expected, abs=1e-6)
    assert result["n_free"] < result["n_lattice"] == 10_571 and result["path_vertices"] > 20
    assert (tmp_path / "graph.png").read_bytes()[:8] == PNG_SIGNATURE


def test_cli_writes_scene_and_graph_pictures(tmp_path, capsys):
    assert main(["plot", "scene", "FetchPickAndThrow", "FetchPush", "--out", str(tmp_path / "scenes"),
                 "--graph-dir", str(tmp_path / "graph")]) == 0
    assert sorted(p.name for p in (tmp_path / "scenes").iterdir()) == ["FetchPickAndThrow.png", "FetchPush.png"]
    assert sorted(p.name for p in (tmp_path / "graph").iterdir()) == ["FetchPickAndThrow.png"]  # paper scenes only
    err = capsys.readouterr().err.splitlines()
    assert f"wrote {tmp_path / 'scenes' / 'FetchPush.png'}" in err
    assert any(line.startswith(f"wrote {tmp_path / 'graph' / 'FetchPickAndThrow.png'} (graph ") for line in err)


def test_cli_refuses_one_out_file_for_the_goals_of_several_runs(tmp_path, capsys):
    out = tmp_path / "goals.png"
    assert main(["plot", "goals", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(out)]) == 2
    assert "--out names the picture of one run" in capsys.readouterr().err
    assert not out.exists()
