import pytest

from ghgg.scenes import SceneError
from ghgg.sweep import completed_iterations, sweep_commands


def fake_run(run_dir, iterations_done):
    run_dir.mkdir(parents=True)
    (run_dir / "config.json").write_text("{}")
    rows = "".join(f"{i},0\n" for i in range(1, iterations_done + 1))
    (run_dir / "progress.csv").write_text("iteration,test_success\n" + rows)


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


def test_sweep_refuses_an_unknown_scene_before_starting_anything(tmp_path):
    with pytest.raises(SceneError, match="unknown scene"):
        sweep_commands(["FetchPush", "Nope"], ["her"], [0], 5, tmp_path, [])
