import sys
import warnings
from dataclasses import replace
from pathlib import Path

import pytest

from ghgg.cli import main
from ghgg.envs.checks import load_scene
from ghgg.envs.scenes import SceneError
from ghgg.runs.rundir import PROGRESS_COLUMNS, csv_line, load_run_config
from ghgg.runs.sweep import (
    BackendMissing,
    completed_iterations,
    grid_cells,
    log_path,
    read_plan,
    run_cell,
    run_grids_ray,
    sweep_commands,
)
from ghgg.training.config import TrainConfig, apply_overrides


def fake_run(run_dir, iterations_done, cut_last_row=False):
    run_dir.mkdir(parents=True)
    (run_dir / "config.json").write_text("{}")
    rows = "".join(csv_line([i] + [0] * (len(PROGRESS_COLUMNS) - 1)) for i in range(1, iterations_done + 1))
    (run_dir / "progress.csv").write_bytes((csv_line(PROGRESS_COLUMNS) + rows).encode()[:-4 if cut_last_row else None])


def test_sweep_skips_finished_runs_resumes_unfinished_and_starts_new_ones(tmp_path):
    fake_run(tmp_path / "FetchPush-her-s0", 5)
    fake_run(tmp_path / "FetchPush-her-s1", 3)
    cells = dict(sweep_commands(["FetchPush"], ["her", "hgg"], [0, 1], 5, tmp_path, ["agent.actor_lr=3e-4"]))
    assert len(cells) == 4
    assert cells[tmp_path / "FetchPush-her-s0"] is None
    resume = cells[tmp_path / "FetchPush-her-s1"]
    assert resume[-2:] == ["--resume", str(tmp_path / "FetchPush-her-s1")] and "--scene" not in resume
    new = cells[tmp_path / "FetchPush-hgg-s1"]
    assert new[new.index("--method") + 1] == "hgg" and new[new.index("--seed") + 1] == "1"
    assert new[-1] == "agent.actor_lr=3e-4" and new[new.index("--iterations") + 1] == "5"
    assert completed_iterations(tmp_path / "FetchPush-her-s1") == 3
    assert completed_iterations(tmp_path / "nothing") == 0


def test_a_run_whose_last_row_a_kill_cut_short_is_resumed_not_skipped(tmp_path):
    fake_run(tmp_path / "FetchPush-her-s0", 5, cut_last_row=True)
    assert completed_iterations(tmp_path / "FetchPush-her-s0") == 4
    command = dict(sweep_commands(["FetchPush"], ["her"], [0], 5, tmp_path, []))[tmp_path / "FetchPush-her-s0"]
    assert command[-2:] == ["--resume", str(tmp_path / "FetchPush-her-s0")]


def test_a_resumed_run_whose_plan_overrides_changed_says_it_keeps_its_own(tmp_path):
    from ghgg.envs.scenes import SCENES
    from ghgg.runs.checkpoint import GhggWarning
    from ghgg.runs.rundir import create_run_dir
    from ghgg.training.config import TrainConfig

    run_dir = tmp_path / "FetchPush-her-s0"
    create_run_dir(run_dir, TrainConfig(method="her", iterations=5), SCENES["FetchPush"]).release()
    with pytest.warns(GhggWarning, match="created with other settings than agent.actor_lr=3e-4"):
        sweep_commands(["FetchPush"], ["her"], [0], 5, tmp_path, ["agent.actor_lr=3e-4"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sweep_commands(["FetchPush"], ["her"], [0], 5, tmp_path, ["agent.actor_lr=1e-3"])  # as it was created


def test_a_run_name_with_a_dot_gets_its_own_log(tmp_path):
    assert log_path(tmp_path / "v1.2-ghgg-s0") == tmp_path / "v1.2-ghgg-s0.log"


def test_sweep_refuses_an_unknown_scene_before_starting_anything(tmp_path):
    with pytest.raises(SceneError, match="unknown scene"):
        sweep_commands(["FetchPush", "Nope"], ["her"], [0], 5, tmp_path, [])


def test_a_ray_task_decides_new_resume_or_done_when_it_runs(tmp_path):
    # The decision is made again inside the task, so a task retried after its node died resumes its run.
    fake_run(tmp_path / "FetchPush-her-s0", 5)
    result = run_cell("FetchPush", "her", 0, 5, str(tmp_path), [], 1)
    assert result["returncode"] == 0 and result["iterations"] == 5 and result["run_dir"] == str(
        tmp_path / "FetchPush-her-s0")
    assert not (tmp_path / "FetchPush-her-s0.log").exists()  # nothing was started


def test_both_backends_take_a_plan_and_skip_its_finished_runs(tmp_path, capsys):
    for name in ("FetchPush-her-s0", "FetchPush-her-s1"):
        fake_run(tmp_path / "runs" / name, 3)
    plan = tmp_path / "plan.toml"
    plan.write_text(f'[[grid]]\nscenes = ["FetchPush"]\nmethods = ["her"]\nseeds = [0, 1]\niterations = 3\n'
                    f'root = "{tmp_path / "runs"}"\n')
    for backend in ("local", "ray"):
        assert main(["sweep", "--plan", str(plan), "--backend", backend]) == 0
        out = capsys.readouterr().out
        assert out.count("done     ") == 2 and "sweep: 2 runs: 0 finished now, 2 already done, 0 failed" in out


def test_ray_backend_missing_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    with pytest.raises(BackendMissing, match=r"pip install 'ghgg\[ray\]'"):
        run_grids_ray([{"scenes": ["FetchPush"], "methods": ["her"], "seeds": [0], "iterations": 1,
                        "root": tmp_path, "overrides": []}])
    assert main(["sweep", "--backend", "ray", "--scenes", "FetchPush", "--root", str(tmp_path)]) == 2
    assert "pip install 'ghgg[ray]'" in capsys.readouterr().err


def test_sweep_refuses_options_of_the_other_backend(tmp_path, capsys):
    assert main(["sweep", "--address", "auto", "--root", str(tmp_path)]) == 2
    assert "--address and --cpus-per-run are options of --backend ray" in capsys.readouterr().err
    assert main(["sweep", "--backend", "ray", "--jobs", "2", "--root", str(tmp_path)]) == 2
    assert "--cpus-per-run" in capsys.readouterr().err


PROJECT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("plan", ["results/plan.toml", "experiments/paper_grid.toml"])
def test_the_projects_queue_reads_and_every_scene_and_override_in_it_is_valid(plan):
    """results/plan.toml is run at the start of every session: a typo there would fail a queue nobody watches."""
    grids = read_plan(PROJECT / plan)
    for grid in grids:
        scenes = [str(PROJECT / s) if s.endswith(".toml") else s for s in grid["scenes"]]  # relative to the root
        assert list(grid_cells({**grid, "scenes": scenes}))  # loads every scene
        apply_overrides(TrainConfig(), grid["overrides"])


def test_the_paper_grid_makes_every_collected_run_of_the_paper_scenes_with_its_own_configuration():
    """experiments/paper_grid.toml is how a reader makes the results again: each run must come out as it was made."""
    grid_runs = {}  # run name: [(config without its scene's name or path, scene)], one per grid that makes it
    for grid in read_plan(PROJECT / "experiments" / "paper_grid.toml"):
        for scene, method, seed in grid_cells(grid):
            cell = [f"scene={scene}", f"method={method}", f"seed={seed}", f"iterations={grid['iterations']}"]
            config = apply_overrides(TrainConfig(), cell + grid["overrides"])
            path = PROJECT / scene if scene.endswith(".toml") else scene
            made = (replace(config, scene=""), load_scene(path))
            grid_runs.setdefault(f"{Path(scene).stem}-{method}-s{seed}", []).append(made)
    folders = ("labyrinth", "pick_noobstacle", "pick_noobstacle/finger_start", "pick_obstacle",
               "pick_obstacle/finger_start", "pick_and_throw")
    collected = [run for folder in folders for run in sorted((PROJECT / "results" / folder / "runs").iterdir())]
    assert len(collected) >= 25
    for run in collected:
        config, scene = load_run_config(run)
        assert (replace(config, scene=""), scene) in grid_runs.get(run.name, []), run


def test_list_says_where_each_run_stands_and_the_hours_left_at_the_runs_own_pace(tmp_path, capsys):
    wall = PROGRESS_COLUMNS.index("wall_s")

    def run_with_rows(run_dir, seconds):  # the first iteration (compilation) is left out of the pace
        run_dir.mkdir(parents=True)
        (run_dir / "config.json").write_text("{}")
        rows = [[i] + [0] * (len(PROGRESS_COLUMNS) - 1) for i in range(1, len(seconds) + 1)]
        for row, s in zip(rows, seconds):
            row[wall] = s
        (run_dir / "progress.csv").write_text("".join(csv_line(r) for r in [list(PROGRESS_COLUMNS), *rows]))

    run_with_rows(tmp_path / "a" / "FetchPush-her-s0", [99, 10, 10])  # done: 3 of 3
    run_with_rows(tmp_path / "a" / "FetchPush-her-s1", [99, 30])  # 2 of 3
    plan = tmp_path / "plan.toml"
    plan.write_text(f'[[grid]]\nscenes = ["FetchPush"]\nmethods = ["her"]\nseeds = [0, 1]\niterations = 3\n'
                    f'root = "{tmp_path / "a"}"\n\n[[grid]]\nscenes = ["FetchPush"]\nmethods = ["hgg"]\nseeds = [0]\n'
                    f'iterations = 360\nroot = "{tmp_path / "b"}"\n')
    assert main(["sweep", "--plan", str(plan), "--jobs", "2", "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[:3] == [f"done     {tmp_path / 'a' / 'FetchPush-her-s0'} (3/3 iterations)",
                         f"resume   {tmp_path / 'a' / 'FetchPush-her-s1'} (2/3 iterations)",
                         f"new      {tmp_path / 'b' / 'FetchPush-hgg-s0'} (0/360 iterations)"]
    # 1 + 360 iterations at (10 + 30) / 2 = 20 s each, two at once: 361 * 20 / 2 s = 1.0 h
    assert lines[3] == ("sweep: 3 runs, 1 done; 361 iterations to go in 2 runs: about 1.0 h with --jobs 2 at 20.0 s "
                        "per iteration (the mean of its runs so far)")
    assert not (tmp_path / "b").exists()  # nothing started, nothing made
