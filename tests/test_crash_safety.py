"""No run is ever lost or silently redone: kills at every file operation of a save, damaged and racing run
directories, and the divergence guard.

A kill is simulated by raising `Killed` (a BaseException, so that no `except Exception` clean-up runs, as
none would after kill -9) at the k-th file operation (mkdir, rename, replace, unlink, rmdir, fsync) of a
chosen step, for every k; the run is then resumed and must end exactly as the uninterrupted one.
"""

import contextlib
import csv
import dataclasses
import importlib.machinery
import json
import os
import shutil
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import pytest

from ghgg.cli import main
from ghgg.core.agent import AgentConfig, TargetClip
from ghgg.core.curriculum import CurriculumConfig, Method
from ghgg.envs.scenes import SCENES
from ghgg.runs.checkpoint import CheckpointError, GhggWarning, VersionWarning, library_versions, read_arrays
from ghgg.runs.loading import load_agent
from ghgg.runs.recorder import Recorder, TrainingRun
from ghgg.runs.rundir import CONFIG_FORMAT, TIMING_COLUMNS, RunDirectoryError, load_run_config
from ghgg.training import loop as train
from ghgg.training.config import TrainConfig
from ghgg.training.loop import TrainingDiverged

# The runs are tests/conftest.py's tiny_config on tiny_scene: seconds long, 10-step episodes, 2 per iteration,
# updates from the first iteration on, a replay buffer of 3 episodes (wraps, and old replay files are deleted, from
# iteration 3 on), G-HGG with its obstacle graph.
PROJECT = Path(__file__).resolve().parent.parent
FILE_OPERATIONS = ("mkdir", "rename", "replace", "unlink", "rmdir", "fsync")


class Killed(BaseException):
    """A simulated kill -9."""


@contextlib.contextmanager
def file_operations(kill_at=None):
    """Log the file operations made inside (as 'name path ...'); raise Killed instead of the kill_at-th (from 1)."""
    log = []
    real = {name: getattr(os, name) for name in FILE_OPERATIONS}

    def wrap(name):
        def operation(*args, **kwargs):
            log.append(" ".join([name, *map(str, args[:2])]))
            if len(log) == kill_at:
                raise Killed(log[-1])
            return real[name](*args, **kwargs)
        return operation

    for name in FILE_OPERATIONS:
        setattr(os, name, wrap(name))
    try:
        yield log
    finally:
        for name, function in real.items():
            setattr(os, name, function)


@contextlib.contextmanager
def kill_in_save(monkeypatch, iteration, kill_at=None):
    """Arm `file_operations` during the end-of-iteration save (goals, replay, best, checkpoint, row) of one
    iteration."""
    real_record = Recorder.record
    logs = []

    def record(self, trainer, made):
        if made.row["iteration"] != iteration:
            return real_record(self, trainer, made)
        with file_operations(kill_at) as log:
            logs.append(log)
            return real_record(self, trainer, made)

    monkeypatch.setattr(Recorder, "record", record)
    try:
        yield logs
    finally:
        monkeypatch.setattr(Recorder, "record", real_record)


def metric_rows(run_dir):
    with open(run_dir / "progress.csv", newline="") as handle:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(handle)]


def listing(run_dir):
    return sorted(str(p.relative_to(run_dir)) for p in run_dir.rglob("*"))


def final_state(run_dir):
    """What must not depend on kills: progress without timings, every file's name, the agent, best/, config."""
    best_manifest = json.loads((run_dir / "best" / "manifest.json").read_text())
    return {"rows": metric_rows(run_dir), "files": listing(run_dir),
            "agent": read_arrays(run_dir / "checkpoint" / "agent.npz"),
            "curriculum": read_arrays(run_dir / "checkpoint" / "curriculum.npz"),
            "best": read_arrays(run_dir / "best" / "agent.npz"), "best_iteration": best_manifest["iteration"],
            "config": json.loads((run_dir / "config.json").read_text()),
            "line_ends": [line[-2:] for line in (run_dir / "progress.csv").read_bytes().splitlines(keepends=True)]}


def assert_same_state(found, expected, what):
    for key in ("rows", "files", "best_iteration", "config", "line_ends"):
        assert found[key] == expected[key], f"{what}: {key}"
    for key in ("agent", "curriculum", "best"):
        assert found[key].keys() == expected[key].keys(), f"{what}: {key}"
        for name, value in expected[key].items():
            np.testing.assert_array_equal(found[key][name], value, err_msg=f"{what}: {key} {name}")


@pytest.fixture(scope="module")
def reference(tmp_path_factory, tiny_config, tiny_scene):
    """The uninterrupted run, and a copy of it as it was after each iteration."""
    root = tmp_path_factory.mktemp("reference")
    trainer = TrainingRun.create(tiny_config, root / "run", scene=tiny_scene)
    snapshots = {}
    while trainer.iteration < tiny_config.iterations:
        trainer.run_iteration()
        snapshots[trainer.iteration] = root / f"after-{trainer.iteration}"
        shutil.copytree(root / "run", snapshots[trainer.iteration])
    trainer.close()
    return final_state(root / "run"), snapshots


def resume_to_the_end(run_dir):
    trainer = TrainingRun.resume(run_dir)
    trainer.run(progress=False)
    trainer.close()


def resume_or_create(run_dir, make_run):
    """TrainingRun.resume(run_dir) where it exists, else a new tiny run there (open, not run)."""
    return TrainingRun.resume(run_dir) if run_dir.exists() else make_run(run_dir, run=False)


def kill_and_resume(monkeypatch, make_run, run_dir, iteration, kill_at):
    """Run run_dir (a copy of the reference after iteration - 1, or a new run) until the kill, then resume."""
    with kill_in_save(monkeypatch, iteration, kill_at):
        trainer = resume_or_create(run_dir, make_run)
        try:
            with pytest.raises(Killed):
                trainer.run(progress=False)
        finally:
            trainer.close()  # what the kill does to the lock
    resume_to_the_end(run_dir)


def save_operations(monkeypatch, make_run, tmp_path, reference, iteration):
    _, snapshots = reference
    run_dir = tmp_path / "count"
    if iteration > 1:
        shutil.copytree(snapshots[iteration - 1], run_dir)
    with kill_in_save(monkeypatch, iteration) as logs:
        trainer = resume_or_create(run_dir, make_run)
        trainer.run_iteration()
        trainer.close()
    return [op.replace(str(run_dir), "RUN") for op in logs[0]]


@pytest.mark.parametrize("iteration", [1, 3])
def test_a_kill_at_any_file_operation_of_a_save_resumes_to_the_uninterrupted_state(monkeypatch, make_run, tmp_path,
                                                                                    reference, iteration):
    # Iteration 1: the first checkpoint and best/; iteration 3: checkpoint.old exists, a replay file expires.
    expected, snapshots = reference
    operations = save_operations(monkeypatch, make_run, tmp_path, reference, iteration)
    for needed in ("rename RUN/checkpoint.tmp RUN/checkpoint", "fsync"):
        assert any(op.startswith(needed) for op in operations), operations
    if iteration == 1:
        assert "rename RUN/best.tmp RUN/best" in operations
    else:
        assert "rename RUN/checkpoint RUN/checkpoint.old" in operations
        assert any(op.startswith("unlink RUN/replay/000001.npz") for op in operations)
    for kill_at, operation in enumerate(operations, start=1):
        run_dir = tmp_path / f"killed-{kill_at}"
        if iteration > 1:
            shutil.copytree(snapshots[iteration - 1], run_dir)
        kill_and_resume(monkeypatch, make_run, run_dir, iteration, kill_at)
        assert_same_state(final_state(run_dir), expected, f"killed at operation {kill_at} ({operation})")


def test_kill_after_the_renames_before_checkpoint_old_is_removed(monkeypatch, make_run, tmp_path, reference):
    # The reported case: every later resume crashed with "Directory not empty: checkpoint -> checkpoint.old".
    expected, snapshots = reference
    operations = save_operations(monkeypatch, make_run, tmp_path, reference, 3)
    # The operation after the second rename and the directory's sync: the first file removed from
    # checkpoint.old (by name, rmtree works relative to the folder). Which file that is, is the file system's
    # directory order (agent.npz on an ext4 disk, manifest.json on tmpfs, where the suite's tmp_path may lie).
    kill_at = 1 + operations.index("rename RUN/checkpoint.tmp RUN/checkpoint") + 2
    removals = {f"unlink {path.name}" for path in (snapshots[2] / "checkpoint").iterdir()}
    assert operations[kill_at - 2].startswith("fsync") and operations[kill_at - 1] in removals, operations
    run_dir = tmp_path / "run"
    shutil.copytree(snapshots[2], run_dir)
    with kill_in_save(monkeypatch, 3, kill_at):
        trainer = TrainingRun.resume(run_dir)
        with pytest.raises(Killed):
            trainer.run(progress=False)
        trainer.close()
    assert (run_dir / "checkpoint.old").is_dir() and (run_dir / "checkpoint" / "manifest.json").is_file()
    resume_to_the_end(run_dir)
    assert not (run_dir / "checkpoint.old").exists()
    assert_same_state(final_state(run_dir), expected, "killed before checkpoint.old was removed")


def test_best_of_a_resumed_run_equals_the_uninterrupted_runs(tmp_path, reference):
    # Stopped after iteration 1 (whose test success set best/), resumed to the end.
    expected, snapshots = reference
    run_dir = tmp_path / "run"
    shutil.copytree(snapshots[1], run_dir)
    resume_to_the_end(run_dir)
    assert_same_state(final_state(run_dir), expected, "resumed after iteration 1")


def test_a_kill_at_any_file_operation_of_creating_a_run_leaves_it_whole_or_absent(make_run, tmp_path, reference):
    expected, _ = reference
    with file_operations() as operations:
        make_run("count", run=False).close()
    assert operations[-1].startswith("rename") and operations[-1].endswith(str(tmp_path / "count"))
    for kill_at in range(1, len(operations) + 1):
        root = tmp_path / f"killed-{kill_at}"
        root.mkdir()
        with file_operations(kill_at), pytest.raises(Killed):
            make_run(root / "run", run=False)
        # The run is not there at all: a new `ghgg train` creates it (and removes the half-built copy).
        assert not (root / "run").exists()
        make_run(root / "run")  # to the end
        assert [p.name for p in root.iterdir()] == ["run"], f"killed at operation {kill_at}"
        assert_same_state(final_state(root / "run"), expected, f"creation killed at operation {kill_at}")


def test_a_run_directory_of_the_code_before_scenes_carried_their_g_hgg_settings_resumes_exactly(make_run,
                                                                                                  tiny_config,
                                                                                                  tmp_path):
    """Its config.json's scene_definition has no stop_fraction and no graph_shape (ghgg took them from the scene's
    name then: FetchPickAndThrow's δ_stop 0.9 and 51 x 51 x 7 lattice); its `config` and the checkpoint's hash
    are as this code writes them (tests/test_config.py). Resumed, it ends as the uninterrupted run."""
    throw = SCENES["FetchPickAndThrow"].replace(max_episode_steps=10)
    settings = dataclasses.replace(tiny_config, iterations=3,
                                   curriculum=CurriculumConfig(pool_size=4, max_dis_samples=10))  # scene's lattice
    make_run("uninterrupted", settings, scene=throw)
    old = tmp_path / "old"
    trainer = make_run(old, settings, scene=throw, run=False)
    trainer.run_iteration()
    trainer.close()
    raw = json.loads((old / "config.json").read_text())
    for key in ("stop_fraction", "graph_shape"):
        del raw["scene_definition"][key]
    (old / "config.json").write_text(json.dumps(raw, indent=2, sort_keys=True))
    scene = load_run_config(old)[1]
    assert (scene.stop_fraction, scene.graph_shape) == (0.9, (51, 51, 7)) and scene == throw
    resumed = TrainingRun.resume(old)
    assert resumed.trainer.curriculum.metric.shape == (51, 51, 7) and resumed.trainer.curriculum.stop_fraction == 0.9
    resumed.run(progress=False)
    resumed.close()
    expected, found = final_state(tmp_path / "uninterrupted"), final_state(old)
    assert found["config"]["config"] == expected["config"]["config"]
    found["config"] = expected["config"]  # the scene definitions differ only by the two keys
    assert_same_state(found, expected, "resumed old-style run directory")


def test_two_runs_created_at_once_on_one_directory(monkeypatch, tiny_config, tiny_scene, tmp_path, capsys):
    # The second process's checks pass before the first renames its directory into place: exactly that
    # moment is forced here by creating the run (the "other process") inside the second one's final rename.
    run_dir = tmp_path / "run"
    real_rename = os.rename
    other = []

    def rename(source, target):
        if str(target) == str(run_dir) and not other:
            other.append(None)  # the other process's own rename goes through
            other[0] = TrainingRun.create(tiny_config, run_dir, scene=tiny_scene)
        return real_rename(source, target)

    monkeypatch.setattr(os, "rename", rename)
    with pytest.raises(RunDirectoryError, match="already exists"):
        TrainingRun.create(tiny_config, run_dir, scene=tiny_scene)
    monkeypatch.setattr(os, "rename", real_rename)
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # the loser's half-built copy is gone
    other[0].run(progress=False)  # the winner's run is intact
    other[0].close()
    assert len(metric_rows(run_dir)) == tiny_config.iterations


# ------------------------------------------------------------------------------- damaged run directories


@pytest.fixture
def two_iterations(tmp_path, reference):
    _, snapshots = reference
    run_dir = tmp_path / "run"
    shutil.copytree(snapshots[2], run_dir)
    return run_dir


def test_resume_refuses_a_best_agent_of_another_configuration(two_iterations):
    manifest_path = two_iterations / "best" / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    manifest["config_hash"] = "0" * 64
    manifest_path.write_text(json.dumps(manifest))
    with pytest.raises(CheckpointError, match="best.*another configuration"):
        TrainingRun.resume(two_iterations)


@pytest.mark.parametrize("found, message", [(1, "an earlier ghgg.*start a new run"),
                                            (99, "format 99.*use the ghgg that wrote it")])
def test_a_checkpoint_of_another_format_is_refused_saying_what_to_do(two_iterations, found, message):
    manifest_path = two_iterations / "checkpoint" / "manifest.json"
    manifest_path.write_text(json.dumps({**json.loads(manifest_path.read_text()), "format": found}))
    with pytest.raises(CheckpointError, match=message):
        TrainingRun.resume(two_iterations)
    with pytest.raises(CheckpointError, match=message):
        load_agent(two_iterations)


def test_resume_refuses_a_run_whose_manifest_is_deleted(two_iterations, capsys):
    run_dir = two_iterations
    (run_dir / "checkpoint" / "manifest.json").unlink()
    before = {path: path.read_bytes() for path in run_dir.rglob("*") if path.is_file()}
    with pytest.raises(CheckpointError, match=r"manifest.json is missing.*progress.csv has 2 rows.*"
                                              r"replay/ holds iterations 1-2.*To recover"):
        TrainingRun.resume(run_dir)
    assert {path: path.read_bytes() for path in run_dir.rglob("*") if path.is_file()} == before  # nothing written
    assert main(["train", "--resume", str(run_dir), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "manifest.json is missing" in err


@pytest.mark.parametrize("iterations", [1, 2])
def test_resume_refuses_a_run_whose_checkpoint_is_deleted(tmp_path, reference, iterations, capsys):
    _, snapshots = reference
    run_dir = tmp_path / "run"
    shutil.copytree(snapshots[iterations], run_dir)
    shutil.rmtree(run_dir / "checkpoint")
    before = (run_dir / "progress.csv").read_text()
    with pytest.raises(RunDirectoryError, match=f"progress.csv has {iterations} rows.*no complete checkpoint.*"
                                                f"silently redo iterations 1-{iterations}.*To recover"):
        TrainingRun.resume(run_dir)
    assert (run_dir / "progress.csv").read_text() == before
    assert main(["train", "--resume", str(run_dir)]) == 2
    assert "no complete checkpoint" in capsys.readouterr().err


def test_resume_names_a_garbage_progress_row(two_iterations):
    path = two_iterations / "progress.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text(lines[0] + "abc,def\r\n" + lines[2])
    with pytest.raises(RunDirectoryError,
                       match=r"progress.csv line 2: expected the row of iteration 1.*found 'abc,def'"):
        TrainingRun.resume(two_iterations)
    path.unlink()
    with pytest.raises(RunDirectoryError, match=r"progress.csv is missing"):
        TrainingRun.resume(two_iterations)


def test_a_row_cut_short_by_a_kill_is_restored_from_the_checkpoint(two_iterations, reference):
    # Killed while appending the row of iteration 2 (after its checkpoint): the checkpoint holds the row.
    path = two_iterations / "progress.csv"
    path.write_bytes(path.read_bytes()[:-20])
    resume_to_the_end(two_iterations)
    assert_same_state(final_state(two_iterations), reference[0], "row cut short")


def test_resume_with_more_iterations_records_them(two_iterations, capsys):
    run_dir = two_iterations
    assert main(["train", "--resume", str(run_dir), "--iterations", "5", "--no-progress"]) == 0
    assert json.loads((run_dir / "config.json").read_text())["config"]["iterations"] == 5
    assert len(metric_rows(run_dir)) == 5
    capsys.readouterr()
    assert main(["train", "--resume", str(run_dir)]) == 0  # a plain resume knows the new length
    assert "already finished its 5 iterations" in capsys.readouterr().err
    with pytest.raises(ValueError, match="expected at least the 5 iterations"):
        TrainingRun.resume(run_dir, iterations=3)


def test_the_manifest_records_versions_and_a_resume_under_others_warns(two_iterations, capsys):
    run_dir = two_iterations
    manifest = json.loads((run_dir / "checkpoint" / "manifest.json").read_text())
    assert manifest["versions"] == library_versions()
    assert set(manifest["versions"]) == {"python", "jax", "jaxlib", "mujoco", "numpy", "cpu"}
    manifest["versions"]["numpy"] = "0.0.1"
    (run_dir / "checkpoint" / "manifest.json").write_text(json.dumps(manifest))
    with pytest.warns(VersionWarning, match=r"numpy 0.0.1 -> .*may no longer be bit-for-bit"):
        TrainingRun.resume(run_dir).close()
    assert main(["train", "--resume", str(run_dir), "--iterations", "3", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "ghgg train: warning:" in err and "numpy 0.0.1 ->" in err and "Traceback" not in err
    assert len(metric_rows(run_dir)) == 3  # and it went on


def test_a_resume_on_another_processor_warns(two_iterations):
    manifest_path = two_iterations / "checkpoint" / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    manifest["versions"]["cpu"] = "GenuineIntel, 6, 85, Intel Xeon [sse4_2 avx avx2 fma avx512f]"
    manifest_path.write_text(json.dumps(manifest))
    with pytest.warns(VersionWarning, match=r"cpu GenuineIntel.* -> .*may no longer be bit-for-bit"):
        TrainingRun.resume(two_iterations).close()


def test_a_checkpoint_without_a_recorded_processor_resumes_without_warning(two_iterations):
    manifest_path = two_iterations / "checkpoint" / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    del manifest["versions"]["cpu"]  # as written before ghgg recorded it
    manifest_path.write_text(json.dumps(manifest))
    with warnings.catch_warnings():
        warnings.simplefilter("error", VersionWarning)
        TrainingRun.resume(two_iterations).close()


class FakeSummaryWriter:
    scalars = []

    def __init__(self, logdir):
        self.logdir = logdir

    def add_scalar(self, key, value, step):
        self.scalars.append((key, step))

    def close(self):
        pass


def test_tensorboard_without_tensorboardx_is_refused_before_anything_is_written(monkeypatch, make_run, tmp_path):
    monkeypatch.setitem(sys.modules, "tensorboardX", None)  # not importable
    with pytest.raises(ValueError, match=r"tensorboard=true: expected the package tensorboardX.*pip install"):
        make_run("run", run=False, tensorboard=True)
    assert list(tmp_path.iterdir()) == []


def test_a_tensorboard_run_resumes_without_tensorboardx(monkeypatch, make_run, tmp_path):
    fake = types.ModuleType("tensorboardX")
    fake.__spec__ = importlib.machinery.ModuleSpec("tensorboardX", None)
    fake.SummaryWriter = FakeSummaryWriter
    monkeypatch.setitem(sys.modules, "tensorboardX", fake)
    make_run("run", tensorboard=True, iterations=1)
    assert ("test_success", 20) in FakeSummaryWriter.scalars
    monkeypatch.setitem(sys.modules, "tensorboardX", None)
    with pytest.warns(GhggWarning, match="tensorboardX is not installed"):
        trainer = TrainingRun.resume(tmp_path / "run", iterations=2)
    trainer.run(progress=False)
    trainer.close()
    assert len(metric_rows(tmp_path / "run")) == 2


# -------------------------------------------------------------------------------------- divergence guard


def test_huge_learning_rates_stop_the_run_and_keep_the_last_checkpoint(make_run, tiny_config, tmp_path, capsys):
    huge = dataclasses.replace(tiny_config.agent, actor_lr=1e3, critic_lr=1e3)
    trainer = make_run("run", run=False, iterations=10, agent=huge)
    with pytest.raises(TrainingDiverged, match=r"diverged in iteration 1: the critic's mean Q was .*outside "
                                               r".*agent.actor_lr=1000, agent.critic_lr=1000.*no checkpoint"):
        trainer.run(progress=False)
    trainer.close()
    assert not (tmp_path / "run" / "checkpoint").exists() and metric_rows(tmp_path / "run") == []
    # From the command line: one line, non-zero.
    assert main(["train", "--scene", "FetchPush", "--run-dir", str(tmp_path / "cli"), "--iterations", "3",
                 "--no-progress", "episodes_per_iteration=2", "rollout_batch=2", "warmup_steps=0",
                 "eval_episodes=1", "updates_per_episode=2", "target_update_every=2",
                 "agent.hidden_size=8", "agent.hidden_layers=1",
                 "agent.batch_size=4", "agent.actor_lr=1e6", "agent.critic_lr=1e6"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("run directory:") and len(err) == 2  # the information line, then the error
    assert err[1].startswith("ghgg train: error: training diverged in iteration 1")
    assert "agent.critic_lr=1e+06" in err[1]


def fake_q(monkeypatch, q_by_iteration, trainer):
    """Make agent.update_many report q_by_iteration[the trainer's iteration] as its mean Q."""
    real = train.agent.update_many

    def update_many(state, batches, **kwargs):
        state, metrics = real(state, batches, **kwargs)
        return state, {**metrics, "q_mean": q_by_iteration[trainer.iteration + 1]}

    monkeypatch.setattr(train.agent, "update_many", update_many)


@pytest.mark.parametrize("blown_up", [13.6, 45.0, 134.0, -56.0])
def test_the_guard_fires_on_the_first_iteration_of_q_outside_the_rewards_range_and_keeps_the_last_good_checkpoint(
        monkeypatch, make_run, tmp_path, blown_up):
    # The positive blow-ups of learning rates 3, 10 and 30 (returns here are <= 0), and one below -50 - 5. Early
    # healthy values just above 0 or just below -50 pass: the bounds for gamma 0.98 are [-55, 5].
    trainer = make_run("run", run=False, iterations=6)
    assert trainer.trainer.q_bounds() == pytest.approx((-55.0, 5.0))
    fake_q(monkeypatch, {1: 0.02, 2: 4.9, 3: -54.9, 4: blown_up, 5: -1.0, 6: -1.0}, trainer)
    with pytest.raises(TrainingDiverged, match=rf"diverged in iteration 4: the critic's mean Q was {blown_up:.3g}, "
                                               r"outside \[-55, 5\] .*last checkpoint \(iteration 3\) is kept"):
        trainer.run(progress=False)
    trainer.close()
    assert json.loads((tmp_path / "run" / "checkpoint" / "manifest.json").read_text())["iteration"] == 3
    assert len(metric_rows(tmp_path / "run")) == 3
    resumed = TrainingRun.resume(tmp_path / "run")  # the kept checkpoint resumes
    assert resumed.iteration == 3
    resumed.close()


def test_every_committed_runs_q_stays_inside_the_guards_bounds():
    """The margin was chosen from these: no committed run would have tripped the guard."""
    runs = sorted(PROJECT.glob("results/**/progress.csv"))
    assert len(runs) >= 25
    for path in runs:
        gamma = json.loads((path.parent / "config.json").read_text())["config"]["agent"]["gamma"]
        settings = TrainConfig(agent=AgentConfig(gamma=gamma))
        low, high = train.Trainer.q_bounds(types.SimpleNamespace(config=settings))
        with open(path, newline="") as handle:
            q = np.array([float(row["q_mean"]) for row in csv.DictReader(handle)])
        q = q[~np.isnan(q)]
        assert ((low <= q) & (q <= high)).all(), f"{path}: q_mean from {q.min()} to {q.max()}"


def test_a_non_finite_parameter_stops_the_run_at_once(monkeypatch, make_run, tmp_path):
    trainer = make_run("run", run=False, iterations=3)
    real = train.agent.update_many

    def update_many(state, batches, **kwargs):
        state, metrics = real(state, batches, **kwargs)
        if trainer.iteration == 1:  # in iteration 2
            layer = dict(state.actor_params[0], b=state.actor_params[0]["b"].at[0].set(np.nan))
            state = state._replace(actor_params=(layer, *state.actor_params[1:]))
        return state, metrics

    monkeypatch.setattr(train.agent, "update_many", update_many)
    with pytest.raises(TrainingDiverged, match=r"iteration 2: non-finite agent state \(.actor_params\[0\]\['b'\]\)"):
        trainer.run(progress=False)
    trainer.close()
    assert json.loads((tmp_path / "run" / "checkpoint" / "manifest.json").read_text())["iteration"] == 1


def test_a_config_json_of_the_first_format_is_read_as_it_was_meant(make_run, tiny_config, tiny_scene, tmp_path):
    """Before CONFIG_FORMAT 2, config.json had no agent.target_clip (the critic clipped the sum) and HGG with
    stop_fraction None never stopped: read back, such a file keeps that meaning; a file of a newer format is
    refused, naming it."""
    settings = dataclasses.replace(tiny_config, iterations=1, method=Method.HGG)
    make_run("run", settings, scene=tiny_scene, run=False).close()
    path = tmp_path / "run" / "config.json"
    raw = json.loads(path.read_text())
    assert raw["config_format"] == CONFIG_FORMAT and load_run_config(tmp_path / "run")[0] == settings
    del raw["config_format"], raw["config"]["agent"]["target_clip"]
    path.write_text(json.dumps(raw))
    old = load_run_config(tmp_path / "run")[0]
    assert old.agent.target_clip is TargetClip.SUM and old.curriculum.stop_fraction == 1.0
    assert old == dataclasses.replace(settings, agent=dataclasses.replace(settings.agent, target_clip=TargetClip.SUM),
                                      curriculum=dataclasses.replace(settings.curriculum, stop_fraction=1.0))
    raw["config_format"] = CONFIG_FORMAT + 1
    path.write_text(json.dumps(raw))
    with pytest.raises(CheckpointError, match=f"config format {CONFIG_FORMAT + 1}.*newer ghgg"):
        load_run_config(tmp_path / "run")
