"""`ghgg sweep --backend ray` on a local Ray instance: the same runs as the local backend, bit for bit."""

import csv
import subprocess
import sys

import pytest
import ray

from ghgg.runs.rundir import TIMING_COLUMNS
from ghgg.runs.sweep import completed_iterations, run_grids, run_grids_ray

# Two runs: seed 0 made by Ray from nothing, seed 1 resumed by Ray after a kill. Every run is a `ghgg train` process
# that compiles its agent, so each run more costs the test about 15 s.
GRID = {"scenes": ["FetchPush"], "methods": ["her"], "seeds": [0, 1], "iterations": 2}
RUNS = ["FetchPush-her-s0", "FetchPush-her-s1"]

# A `ghgg train` killed after the first of its two iterations: the run made as the CLI makes it, stopped there.
KILLED_RUN = """
import sys
from ghgg.training.config import apply_overrides
from ghgg.training.config import TrainConfig
from ghgg.runs.recorder import TrainingRun
config = apply_overrides(TrainConfig(), ["scene=FetchPush", "method=her", "seed=1", "iterations=2", *sys.argv[2:]])
TrainingRun.create(config, sys.argv[1], sim_threads=1).run_iteration()
"""


def metric_rows(run_dir):
    with open(run_dir / "progress.csv", newline="") as handle:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(handle)]


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False)
    yield
    ray.shutdown()


def test_ray_sweep_resumes_a_killed_run_skips_finished_ones_and_matches_the_local_backend(tmp_path, local_ray,
                                                                                         capsys, tiny_overrides):
    grid = {**GRID, "overrides": list(tiny_overrides)}
    local, distributed = tmp_path / "local", tmp_path / "ray"
    assert run_grids([{**grid, "root": local}], jobs=2) == 0
    killed = distributed / "FetchPush-her-s1"
    subprocess.run([sys.executable, "-c", KILLED_RUN, str(killed), *tiny_overrides], check=True, timeout=300)
    assert completed_iterations(killed) == 1
    capsys.readouterr()

    assert run_grids_ray([{**grid, "root": distributed}], cpus_per_run=1) == 0
    out = capsys.readouterr().out
    assert "sweep: 2 runs submitted to Ray (1 CPUs each), 0 already done" in out
    assert sum(line.startswith(f"[{k}/2] finished ") for k in range(1, 3) for line in out.splitlines()) == 2
    assert "sweep: 2 runs: 2 finished now, 0 already done, 0 failed" in out
    for name in RUNS:
        rows = metric_rows(distributed / name)
        assert [row["iteration"] for row in rows] == ["1", "2"], name
        assert rows == metric_rows(local / name), name  # the resumed run too: resumed, not restarted

    assert run_grids_ray([{**grid, "root": distributed}], cpus_per_run=1) == 0  # all finished: nothing runs
    out = capsys.readouterr().out
    assert out.count("done     ") == 2 and "sweep: 2 runs: 0 finished now, 2 already done, 0 failed" in out
