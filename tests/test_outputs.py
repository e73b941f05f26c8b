"""Where each command writes when no --out says where (out/, ignored by git), and the `wrote PATH` line it prints
for every file: no command drops files into the current directory or over a committed page unasked."""

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from ghgg.cli import main

ROOT = Path(__file__).resolve().parents[1]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def here(tmp_path, monkeypatch):
    """An empty working directory: whatever a command writes there by default is what it left behind."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def written(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def wrote_lines(capsys) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if line.startswith("wrote ")]


def test_plot_curves_writes_out_curves_png(fake_run, here, capsys):
    run = fake_run(here / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    assert main(["plot", "curves", str(run)]) == 0
    assert wrote_lines(capsys) == ["wrote out/curves.png"]
    assert (here / "out" / "curves.png").read_bytes()[:8] == PNG_SIGNATURE
    assert [p for p in written(here) if not p.startswith("runs/")] == ["out/curves.png"]


def test_plot_goals_writes_one_picture_per_run_and_view_under_out_goals(fake_run, here, capsys):
    run = fake_run(here / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.0, 0.0], goals=True)
    assert main(["plot", "goals", str(run)]) == 0
    assert main(["plot", "goals", str(run), "--view", "side"]) == 0
    assert wrote_lines(capsys) == ["wrote out/goals/FetchPushLabyrinth-ghgg-s0.png",
                                   "wrote out/goals/FetchPushLabyrinth-ghgg-s0_side.png"]
    assert [p for p in written(here) if not p.startswith("runs/")] == [
        "out/goals/FetchPushLabyrinth-ghgg-s0.png", "out/goals/FetchPushLabyrinth-ghgg-s0_side.png"]
    assert not (run / "goals.png").exists()  # a collected run in results/ stays as committed


def test_plot_goals_refuses_two_runs_that_would_share_a_picture(fake_run, here, capsys):
    first = fake_run(here / "a", "FetchPushLabyrinth-ghgg-s0", [0.0], goals=True)
    second = fake_run(here / "b", "FetchPushLabyrinth-ghgg-s0", [0.0], goals=True)
    assert main(["plot", "goals", str(first), str(second)]) == 2
    assert "FetchPushLabyrinth-ghgg-s0 would share out/goals/<run>.png" in capsys.readouterr().err
    assert not (here / "out").exists()


def test_plot_scene_writes_under_out_scenes(here, capsys):
    assert main(["plot", "scene", "FetchPush"]) == 0
    assert wrote_lines(capsys) == ["wrote out/scenes/FetchPush.png"]
    assert written(here) == ["out/scenes/FetchPush.png"]


def test_graph_writes_its_picture_under_out(here, capsys):
    assert main(["graph", "--scene", "FetchPush"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats["png"] == "out/FetchPush-graph.png"
    assert written(here) == ["out/FetchPush-graph.png"]


def test_graph_says_where_it_wrote(here, capsys):
    assert main(["graph", "--scene", "FetchPush", "--out", "pictures/g.png"]) == 0
    assert wrote_lines(capsys) == ["wrote pictures/g.png"]


def summary_file(fake_run, root: Path) -> Path:
    run = fake_run(root / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    assert main(["summary", str(run), "--out", str(root / "labyrinth" / "summary.json")]) == 0
    return root / "labyrinth" / "summary.json"


def test_summary_writes_only_where_out_says_and_says_so(fake_run, here, capsys):
    run = fake_run(here / "runs", "FetchPushLabyrinth-ghgg-s0", [0.0, 0.5, 1.0])
    assert main(["summary", str(run)]) == 0
    assert wrote_lines(capsys) == [] and [p for p in written(here) if not p.startswith("runs/")] == []
    assert main(["summary", str(run), "--out", "s.json"]) == 0
    assert wrote_lines(capsys) == ["wrote s.json"] and (here / "s.json").is_file()


def test_report_leaves_the_committed_page_alone_unless_out_names_it(fake_run, here, capsys):
    summary = summary_file(fake_run, here)
    committed = here / "results" / "README.md"
    committed.parent.mkdir()
    committed.write_text("the committed page\n")
    capsys.readouterr()
    assert main(["report", str(summary)]) == 0
    out = capsys.readouterr()
    assert out.err.splitlines() == ["wrote out/results.md"] and "| FetchPushLabyrinth |" in out.out
    assert committed.read_text() == "the committed page\n"
    assert "(../labyrinth/)" in (here / "out" / "results.md").read_text()  # links still lead to the folder
    readme = here / "README.md"
    readme.write_text("# page\n<!-- results table: made by `ghgg report`, do not edit by hand -->\n"
                      "<!-- end of results table -->\n")
    assert main(["report", str(summary), "--out", str(committed), "--readme", str(readme)]) == 0
    assert wrote_lines(capsys) == [f"wrote {committed}", f"wrote {readme} (its results table)"]
    assert committed.read_text().startswith("# Results against the paper")


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="needs git and the checkout")
def test_the_default_output_folder_is_ignored_by_git():
    for path in ("out/curves.png", "out/goals/run.png", "out/videos/run.mp4", "out/results.md"):
        assert subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT).returncode == 0, path
