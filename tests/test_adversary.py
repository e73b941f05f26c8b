"""What an adversary broke (issue 40, section 7): each case as it was reported, and what it must do now.

Bad settings are refused in one line that names the setting as typed, before any run directory exists; files of
the wrong shape are named; two processes never train one run; a reader of a checkpoint being saved sees the old or
the new one; a sweep's trainers die with it; every interrupt is one line.
"""

from __future__ import annotations

import dataclasses
import errno
import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ghgg.analysis.summary import read_provenance
from ghgg.cli import main
from ghgg.core.agent import AgentConfig
from ghgg.core.checks import SettingError
from ghgg.core.curriculum import CurriculumConfig
from ghgg.core.replay import ReplayConfig
from ghgg.envs.scenes import SCENES, scene_to_dict
from ghgg.runs.checkpoint import CheckpointError
from ghgg.runs.loading import load_agent
from ghgg.runs.recorder import TrainingRun
from ghgg.runs.rundir import (
    PROGRESS_COLUMNS,
    RunDirectoryError,
    csv_line,
    load_run_config,
)
from ghgg.runs.sweep import completed_iterations, run_grids, sweep_commands
from ghgg.training.config import (
    TrainConfig,
    apply_overrides,
    check_with_scene,
    config_from_dict,
)

# The finished run of these tests: tests/conftest.py's tiny_config (an iteration in about a second) for 3 iterations.
FINISHED_ITERATIONS = 3


def one_error_line(capsys, command: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"ghgg {command}: error: "), err
    assert "unexpected" not in err[0] and "Traceback" not in err[0], err
    return err[0][len(f"ghgg {command}: error: "):]


def toml_text(value) -> str:
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {toml_text(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def write_scene(path, **changes) -> str:
    """FetchPush as a .toml scene file, with top-level `changes`."""
    raw = {**scene_to_dict(SCENES["FetchPush"]), **changes}
    path.write_text("".join(f"{key} = {toml_text(value)}\n" for key, value in raw.items()))
    return str(path)


# ------------------------------------------------------------------------------------- 6. validation gaps

REFUSED = [
    # (override, the key the message starts with, what it says was found)
    ("curriculum.lipschitz=nan", "curriculum.lipschitz: expected a finite number > 0", "found nan"),
    ("curriculum.start_distance_weight=nan", "curriculum.start_distance_weight: expected a finite number >= 0",
     "found nan"),
    ("action_noise_std=nan", "action_noise_std: expected a finite number >= 0", "found nan"),
    ("action_noise_std=inf", "action_noise_std: expected a finite number >= 0", "found inf"),
    ("iterations=1e99", "iterations: expected an integer in 1..999999", "found 1e+99"),
    ("curriculum.min_object_motion=inf", "curriculum.min_object_motion: expected a finite number >= 0", "found inf"),
    ("seed=-1", "seed: expected an integer >= 0", "found -1"),
    ("curriculum.graph_shape=31x31", "curriculum.graph_shape: expected 3 integers >= 2", "found 31x31"),
    ("agent.actor_lr=abc", "agent.actor_lr: expected a finite number > 0", "found 'abc'"),
    ("curriculum.graph_neighbourhood=100", "curriculum.graph_neighbourhood: expected an integer in 1..10",
     "found 100"),
    ("curriculum.graph_shape=1000x1000x1000", "curriculum.graph_shape=1000x1000x1000", "would need"),
    ("replay.capacity_episodes=1e9", "replay.capacity_episodes=1000000000 × max_episode_steps=100", "would need"),
    ("curriculum.stop_check_targets=1e9", "curriculum.stop_check_targets=1000000000", "would need"),
    ("curriculum.pool_size=10", "curriculum.pool_size: expected at least episodes_per_iteration=50", "found 10"),
]


@pytest.mark.parametrize("override, starts, found", REFUSED, ids=[case[0] for case in REFUSED])
def test_a_bad_setting_is_one_line_naming_it_as_typed_before_a_run_directory_exists(tmp_path, capsys, override,
                                                                                    starts, found):
    run_dir = tmp_path / "run"
    assert main(["train", "--run-dir", str(run_dir), "--no-progress", override]) == 2
    line = one_error_line(capsys, "train")
    assert line.startswith(starts) and found in line and "Fix: " in line, line
    assert not run_dir.exists() and list(tmp_path.iterdir()) == []


def test_the_memory_estimate_names_the_number_and_lets_the_defaults_through():
    check_with_scene(TrainConfig(), SCENES["FetchPushLabyrinth"], 25, 3, 4)  # the paper's recipe fits 23 GiB
    check_with_scene(TrainConfig(), SCENES["FetchPickAndThrow"], 25, 3, 4, memory=2 ** 30)  # and 1 GiB
    with pytest.raises(ValueError, match=r"max_episode_steps=100000000 \(the scene's\) × episodes_per_iteration=50: "
                                         r"the goal matching would need [\d.,]+ TiB of memory \(the run at least "
                                         r"[\d.,]+ TiB\), more than this machine's 1 GiB\. Fix: .*, or a scene of "
                                         r"fewer max_episode_steps"):
        check_with_scene(TrainConfig(), SCENES["FetchPush"].replace(max_episode_steps=100_000_000), 25, 3, 4,
                         memory=2 ** 30)
    her = apply_overrides(TrainConfig(), ["method=her"])
    with pytest.raises(ValueError, match=r"^replay.capacity_episodes=10000 × max_episode_steps=100000000 \(the "
                                         r"scene's\): the replay buffer would need"):
        check_with_scene(her, SCENES["FetchPush"].replace(max_episode_steps=100_000_000), 25, 3, 4)


def test_every_config_names_its_fields_in_one_style_with_a_fix():
    cases = [(lambda: AgentConfig(hidden_size=True), "agent.hidden_size: expected an integer >= 1, found True. "
                                                     "Fix: e.g. agent.hidden_size=256"),
             (lambda: ReplayConfig(relabel_ratio=float("nan")),
              "replay.relabel_ratio: expected a number in [0, 1], found nan. Fix: e.g. replay.relabel_ratio=0.8 "
              "(HER's 'future' with k = 4)"),
             (lambda: CurriculumConfig(pool_size=0), "curriculum.pool_size: expected an integer >= 1, found 0. "
                                                     "Fix: e.g. curriculum.pool_size=1000"),
             (lambda: TrainConfig(warmup_steps=-1), "warmup_steps: expected an integer >= 0, found -1. "
                                                    "Fix: e.g. warmup_steps=10000")]
    for make, message in cases:
        with pytest.raises(SettingError) as caught:
            make()
        assert str(caught.value) == message
    # From config.json as from the command line: the key as typed, not "config.agent.actor_lr".
    with pytest.raises(SettingError, match=r"^agent\.actor_lr: expected a finite number > 0, found 'abc'\. "
                                           r"Fix: e.g\. agent\.actor_lr=0\.001$"):
        config_from_dict(TrainConfig, {"agent": {"actor_lr": "abc"}})
    assert apply_overrides(TrainConfig(), ["iterations=1e3", "curriculum.graph_shape=31x31x21"]).iterations == 1000


def test_a_sweep_refuses_a_scene_whose_name_would_leave_its_root(tmp_path, capsys):
    scene = write_scene(tmp_path / "escape.toml", name="../../escape")
    with pytest.raises(RunDirectoryError, match=r"scene name '\.\./\.\./escape': expected a plain file name"):
        sweep_commands([scene], ["her"], [0], 1, tmp_path / "root", [])
    assert main(["sweep", "--scenes", scene, "--methods", "her", "--root", str(tmp_path / "root")]) == 2
    assert "expected a plain file name" in one_error_line(capsys, "sweep")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["escape.toml"]


def test_a_toml_scenes_default_run_directory_is_named_after_the_scene(tiny_overrides, tmp_path, monkeypatch, capsys):
    scene = write_scene(tmp_path / "my_file.toml", name="MyPush")
    monkeypatch.chdir(tmp_path)
    assert main(["train", "--scene", scene, "--method", "her", "--iterations", "1", "--no-progress",
                 *tiny_overrides]) == 0
    assert (tmp_path / "runs" / "MyPush-her-s0" / "progress.csv").is_file()
    assert not (tmp_path / "runs" / "my_file-her-s0").exists()
    assert load_run_config(tmp_path / "runs" / "MyPush-her-s0")[0].scene == scene  # the path, as given


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory, tiny_config, tiny_scene):
    run_dir = tmp_path_factory.mktemp("finished") / "run"
    config = dataclasses.replace(tiny_config, iterations=FINISHED_ITERATIONS)
    run = TrainingRun.create(config, run_dir, scene=tiny_scene)
    run.run(progress=False)
    run.close()
    return run_dir


@pytest.fixture
def run_copy(finished_run, tmp_path):
    shutil.copytree(finished_run, tmp_path / "run")
    return tmp_path / "run"


@pytest.mark.parametrize("content", ["[]", '{"config": [], "scene_definition": {}}', '"text"', '{"config": {}}'])
def test_a_config_json_of_the_wrong_shape_is_named(run_copy, capsys, content):
    (run_copy / "config.json").write_text(content)
    with pytest.raises(CheckpointError, match=r"config.json: expected an object with the tables config and "
                                              r"scene_definition"):
        load_run_config(run_copy)
    assert main(["eval", str(run_copy), "--episodes", "1"]) == 2
    assert "config.json: expected an object" in one_error_line(capsys, "eval")
    assert main(["train", "--resume", str(run_copy)]) == 2
    assert "config.json: expected an object" in one_error_line(capsys, "train")


@pytest.mark.parametrize("content", ["[]", '{"files": []}', '{"files": {"agent.npz": 3}}',
                                     '{"files": {}, "iteration": "2"}'])
def test_a_manifest_of_the_wrong_shape_is_named(run_copy, capsys, content):
    (run_copy / "checkpoint" / "manifest.json").write_text(content)
    with pytest.raises(CheckpointError, match=r"checkpoint/manifest.json: expected an object whose files maps"):
        load_agent(run_copy)
    assert main(["eval", str(run_copy), "--episodes", "1"]) == 2
    assert "manifest.json: expected an object" in one_error_line(capsys, "eval")
    assert main(["train", "--resume", str(run_copy)]) == 2
    assert "manifest.json: expected an object" in one_error_line(capsys, "train")


def test_a_path_that_does_not_exist_is_said_not_to_exist(tmp_path, capsys):
    assert main(["eval", str(tmp_path / "nowhere")]) == 2
    assert one_error_line(capsys, "eval") == f"{tmp_path / 'nowhere'} does not exist"
    (tmp_path / "empty").mkdir()
    assert main(["eval", str(tmp_path / "empty")]) == 2
    assert "is not a ghgg run directory (no config.json)" in one_error_line(capsys, "eval")


# ------------------------------------------------------------------------- 8. a non-numeric progress value

def test_resume_refuses_a_progress_value_that_is_no_number_naming_the_line(run_copy, capsys):
    path = run_copy / "progress.csv"
    lines = path.read_text().splitlines(keepends=True)
    fields = lines[2].split(",")
    fields[3] = "abc"  # test_success of iteration 2
    path.write_text("".join(lines[:2]) + ",".join(fields) + "".join(lines[3:]))
    before = {p: p.read_bytes() for p in run_copy.rglob("*") if p.is_file()}
    with pytest.raises(RunDirectoryError, match=r"progress.csv line 3, column test_success: expected a number, "
                                                r"found 'abc'\. Fix: write the number back \(nan where it is lost\)"):
        TrainingRun.resume(run_copy, iterations=4)
    assert main(["train", "--resume", str(run_copy), "--iterations", "4"]) == 2
    assert "line 3, column test_success" in one_error_line(capsys, "train")
    assert {p: p.read_bytes() for p in run_copy.rglob("*") if p.is_file()} == before
    # The advice works: with nan written back the run resumes (and summaries read it).
    path.write_text("".join(lines[:2]) + ",".join(fields).replace("abc", "nan") + "".join(lines[3:]))
    run = TrainingRun.resume(run_copy, iterations=4)
    run.run(progress=False)
    run.close()
    assert len(path.read_text().splitlines()) == 5


# ------------------------------------------------------------------------------------------- 9. disk full

def test_a_full_disk_names_the_file_and_the_checkpoint_kept(run_copy, monkeypatch, capsys):
    real_fsync = os.fsync

    def fsync(descriptor):
        if os.readlink(f"/proc/self/fd/{descriptor}").endswith("replay/000004.npz.tmp"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_fsync(descriptor)

    monkeypatch.setattr(os, "fsync", fsync)
    assert main(["train", "--resume", str(run_copy), "--iterations", "4", "--no-progress"]) == 2
    line = one_error_line(capsys, "train")
    assert line == (f"[Errno 28] No space left on device: {run_copy / 'replay' / '000004.npz'} (saving iteration 4); "
                    f"the checkpoint of iteration 3 is kept in {run_copy / 'checkpoint'}: free some space, then "
                    f"resume with `ghgg train --resume {run_copy}`")
    assert not (run_copy / "replay" / "000004.npz.tmp").exists()  # the half-written file gave its space back
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert main(["train", "--resume", str(run_copy), "--no-progress"]) == 0  # as the message says
    assert len((run_copy / "progress.csv").read_text().splitlines()) == 5


# ------------------------------------------------------------------------------- 1. two processes, one run

def hold_lock_in_another_process(run_dir):
    """A process holding the run's lock, as a trainer does (returns it after it has the lock)."""
    child = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom ghgg.runs.rundir import RunLock\n"
                              "lock = RunLock(sys.argv[1])\nprint('locked', flush=True)\ntime.sleep(60)", str(run_dir)],
                             stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "locked"
    return child


def test_no_file_can_be_deleted_to_let_a_second_process_train_a_run(run_copy, capsys):
    assert not (run_copy / "lock").exists()  # nothing in a run directory looks like a stale lock
    child = hold_lock_in_another_process(run_copy)
    try:
        for path in sorted(run_copy.iterdir()):  # whatever a user deletes, the lock stays
            assert path.name != "lock"
        with pytest.raises(RunDirectoryError, match="is being trained by another process"):
            TrainingRun.resume(run_copy, iterations=4)
        assert main(["train", "--resume", str(run_copy), "--iterations", "4"]) == 2
        assert one_error_line(capsys, "train") == f"{run_copy} is being trained by another process"
    finally:
        child.kill()
        child.wait()
    run = TrainingRun.resume(run_copy, iterations=4)  # free again once the holder is gone
    run.run(progress=False)
    run.close()
    assert [int(line.split(",")[0]) for line in (run_copy / "progress.csv").read_text().splitlines()[1:]] == [1, 2, 3, 4]


def test_the_lock_file_of_an_earlier_ghgg_is_respected_while_held_and_removed_after(run_copy):
    with open(run_copy / "lock", "w") as earlier:  # an earlier ghgg training the run holds RUN/lock
        fcntl.flock(earlier, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(RunDirectoryError, match=r"being trained by another process \(an earlier ghgg"):
            TrainingRun.resume(run_copy)
    TrainingRun.resume(run_copy).close()
    assert not (run_copy / "lock").exists()


def test_a_run_directory_replaced_under_a_trainer_is_not_written_into(run_copy):
    run = TrainingRun.resume(run_copy, iterations=4)
    run_copy.rename(run_copy.with_name("moved"))
    shutil.copytree(run_copy.with_name("moved"), run_copy)
    before = (run_copy / "progress.csv").read_text()
    with pytest.raises(RunDirectoryError, match="was replaced by another directory while this process held it"):
        run.run_iteration()
    run.close()
    assert (run_copy / "progress.csv").read_text() == before and not (run_copy / "goals" / "000004.npz").exists()


# ------------------------------------------------------------------------ 7. reading a checkpoint being saved

SAVER = """
import shutil, sys, time
from pathlib import Path
from ghgg.runs.checkpoint import read_json, replace_directory, staging_directory, write_manifest
run, seconds = Path(sys.argv[1]), float(sys.argv[2])
source = run.with_name("source")
meta = {k: v for k, v in read_json(source / "manifest.json").items() if k != "files"}
print("saving", flush=True)
end, iteration = time.monotonic() + seconds, 100
while time.monotonic() < end:  # Recorder._save_checkpoint's steps, as fast as they go
    iteration += 1
    staging = staging_directory(run / "checkpoint")
    for name in ("agent.npz", "curriculum.npz", "loop.json"):
        shutil.copyfile(source / name, staging / name)
    write_manifest(staging, ["agent.npz", "curriculum.npz", "loop.json"], {**meta, "iteration": iteration})
    replace_directory(run / "checkpoint")
print(iteration - 100, flush=True)
"""


def test_a_checkpoint_read_while_it_is_being_saved_is_the_old_or_the_new_one(run_copy):
    shutil.copytree(run_copy / "checkpoint", run_copy.with_name("source"))
    saver = subprocess.Popen([sys.executable, "-c", SAVER, str(run_copy), "6"], stdout=subprocess.PIPE, text=True)
    assert saver.stdout.readline().strip() == "saving"
    seen = set()
    while saver.poll() is None:
        _, _, state, iteration = load_agent(run_copy)  # raised "is not a complete checkpoint" or FileNotFoundError
        seen.add(iteration)
    saves = int(saver.stdout.read().split()[-1])
    assert saver.returncode == 0 and saves > 50 and len(seen) > 5, (saves, seen)
    # The copied run's own checkpoint (iteration 3) until the first save is in place, then one of the saved ones.
    assert all(100 < iteration <= 100 + saves or iteration == FINISHED_ITERATIONS for iteration in seen), seen


# ------------------------------------------------------------------------------- 4. a sweep and its trainers

def trainers_of(root) -> list[int]:
    """The pids of the `ghgg train` processes writing under root."""
    pids = []
    for entry in os.listdir("/proc"):
        try:
            command = (Path("/proc") / entry / "cmdline").read_bytes().split(b"\0")
        except (OSError, ValueError):
            continue
        if entry.isdigit() and b"train" in command and any(str(root).encode() in part for part in command):
            pids.append(int(entry))
    return pids


def wait_for(condition, seconds: float, what: str):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if found := condition():
            return found
        time.sleep(0.2)
    raise AssertionError(f"not within {seconds} s: {what}")


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_a_killed_sweeps_trainers_die_with_it(tiny_overrides, tmp_path, how):
    root = tmp_path / "root"
    sweep = subprocess.Popen([sys.executable, "-m", "ghgg.cli", "sweep", "--scenes", "FetchPush", "--methods", "her",
                              "--seeds", "0", "1", "--iterations", "300", "--jobs", "2", "--root", str(root),
                              *tiny_overrides], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        trainers = wait_for(lambda: len(trainers_of(root)) == 2 and trainers_of(root), 60, "two trainers")
        wait_for(lambda: all(completed_iterations(root / f"FetchPush-her-s{seed}") >= 1 for seed in (0, 1)), 60,
                 "an iteration of each")
        sweep.send_signal(how)
        sweep.wait(timeout=60)
        wait_for(lambda: not any(Path(f"/proc/{pid}").exists() for pid in trainers), 60, "the trainers gone")
    finally:
        sweep.kill()
        for pid in trainers_of(root):
            os.kill(pid, signal.SIGKILL)


def test_a_sweep_waits_for_a_run_another_process_trains_and_decides_again(tmp_path, capsys):
    run_dir = tmp_path / "FetchPush-her-s0"
    run_dir.mkdir()
    (run_dir / "config.json").write_text("{}")
    row = [csv_line([i] + [0] * (len(PROGRESS_COLUMNS) - 1)) for i in (1, 2)]
    (run_dir / "progress.csv").write_text(csv_line(PROGRESS_COLUMNS) + row[0])  # 1 of 2 iterations done
    # Another process trains it for 3 s and finishes it (re-running the sweep called it "failed (2)").
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom ghgg.runs.rundir import RunLock\n"
                               "lock = RunLock(sys.argv[1])\nprint('locked', flush=True)\ntime.sleep(3)\n"
                               "open(sys.argv[1] + '/progress.csv', 'a').write(sys.argv[2])", str(run_dir), row[1]],
                              stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "locked"
    start = time.monotonic()
    grid = {"scenes": ["FetchPush"], "methods": ["her"], "seeds": [0], "iterations": 2, "root": tmp_path,
            "overrides": []}
    assert run_grids([grid], jobs=1) == 0
    assert holder.wait() == 0 and time.monotonic() - start >= 2.5
    out = capsys.readouterr().out
    assert out.startswith(f"waiting  {run_dir} (another process trains it; decided again when it ends)\n"
                          f"done     {run_dir}\n")
    assert "sweep: 1 runs: 0 finished now, 1 already done, 0 failed" in out


# ------------------------------------------------------------------------------------- 7.2 interrupts

def train_process(run_dir, overrides) -> subprocess.Popen:
    """`ghgg train` with the signals' default actions, as a command typed in a terminal has them: pytest may itself
    run in the background (SIGINT ignored) or under nohup (SIGHUP ignored), and ghgg keeps ignoring a signal it was
    started ignoring. A signal this process handles starts at its default action in the child."""
    earlier = {signum: signal.signal(signum, signal.default_int_handler) for signum in (signal.SIGINT, signal.SIGHUP)}
    try:
        return subprocess.Popen([sys.executable, "-m", "ghgg.cli", "train", "--scene", "FetchPush", "--method", "her",
                                 "--iterations", "300", "--no-progress", "--run-dir", str(run_dir), *overrides],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    finally:
        for signum, handler in earlier.items():
            signal.signal(signum, handler)


def catches_sigterm(pid: int) -> bool:
    """Whether the process has a handler for SIGTERM (Linux's SigCgt mask): ghgg's, which Python has not by itself."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught, 16) >> (signal.SIGTERM - 1) & 1)


@pytest.mark.parametrize("how, when", [(signal.SIGINT, 0.3), (signal.SIGTERM, 1.5), (signal.SIGHUP, "training"),
                                       (signal.SIGINT, "training")])
def test_an_interrupt_at_any_moment_is_one_line_and_leaves_a_run_that_resumes(tiny_overrides, tmp_path, how, when):
    run_dir = tmp_path / "run"
    process = train_process(run_dir, tiny_overrides)
    try:
        if when == "training":
            wait_for(lambda: completed_iterations(run_dir) >= 1, 120, "an iteration")
        else:  # start-up once the command runs (Python's own start comes first): importing JAX, building the scene,
            wait_for(lambda: catches_sigterm(process.pid), 60, "ghgg's signal handlers")  # making the run directory
            time.sleep(when)
        process.send_signal(how)
        _, err = process.communicate(timeout=120)
    finally:
        process.kill()
    name = signal.Signals(how).name
    assert process.returncode == 128 + how, err
    lines = err.strip().splitlines()
    assert lines and lines[-1].startswith(f"ghgg train: interrupted ({name})"), err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    if (run_dir / "config.json").is_file():  # the hint only where there is something to resume, and it resumes
        assert lines[-1] == f"ghgg train: interrupted ({name}); resume with `ghgg train --resume {run_dir}`", err
        done = completed_iterations(run_dir)
        assert main(["train", "--resume", str(run_dir), "--iterations", str(done + 1), "--no-progress"]) == 0
        assert completed_iterations(run_dir) == done + 1
    else:
        assert lines[-1] == f"ghgg train: interrupted ({name})", err
        assert not run_dir.exists()


# ------------------------------------------------------------------------------------- 5. what made a run

def test_a_run_records_the_commit_and_machine_that_made_it_and_each_that_resumed_it(run_copy, monkeypatch):
    recorded = json.loads((run_copy / "provenance.json").read_text())
    assert recorded["cores"] == os.cpu_count() and recorded["cpu"] == recorded["versions"]["cpu"]
    assert {"python", "jax", "jaxlib", "mujoco", "numpy"} <= set(recorded["versions"])
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent)
    if commit.returncode == 0:  # tests run from a checkout: its commit, and a bool for uncommitted changes
        assert recorded["commit"] == commit.stdout.strip() and isinstance(recorded["dirty"], bool)
    assert [session["from_iteration"] for session in recorded["sessions"]] == [0]
    monkeypatch.setenv("GHGG_SOURCE_COMMIT", "0123abcd" * 5)  # an exported copy of a commit, as the queue runs
    assert main(["train", "--resume", str(run_copy), "--iterations", "4", "--no-progress"]) == 0
    recorded = json.loads((run_copy / "provenance.json").read_text())
    assert [(s["from_iteration"], s["commit"], s["dirty"]) for s in recorded["sessions"]][1:] == [
        (3, "0123abcd" * 5, False)]
    assert recorded["commit"] != "0123abcd" * 5  # the top level stays the creator
    assert read_provenance(run_copy)["machine"] == f"{recorded['host']} ({recorded['cpu']})"


def test_a_damaged_provenance_file_is_named_before_a_resume_changes_anything(run_copy, capsys):
    (run_copy / "provenance.json").write_text("[1, 2]")
    before = (run_copy / "progress.csv").read_text()
    assert main(["train", "--resume", str(run_copy), "--iterations", "4", "--no-progress"]) == 2
    assert one_error_line(capsys, "train") == (f"{run_copy / 'provenance.json'}: expected an object with a list "
                                               "'sessions'; delete it to start it again")
    assert (run_copy / "progress.csv").read_text() == before
