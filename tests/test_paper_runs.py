"""The authors' per-run logs (results/paper_runs/) are the runs behind the paper's curves (ghgg/data)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ghgg.analysis.summary import first_reaching, moving_average, paper_curves

FOLDER = Path(__file__).resolve().parents[1] / "results" / "paper_runs"


def runs_by_setting() -> dict[tuple[str, str], np.ndarray]:
    with open(FOLDER / "paper_runs.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    out: dict[tuple[str, str], list[list[float]]] = {}
    for row in rows:
        out.setdefault((row["scene"], row["method"]), []).append([float(row[f"run{k}"]) for k in range(1, 6)])
    return {key: np.array(values).T for key, values in out.items()}  # [5 runs, iterations]


def test_the_median_of_the_runs_smoothed_over_15_iterations_is_the_paper_curve():
    runs, curves = runs_by_setting(), paper_curves()
    assert set(runs) == set(curves)
    for (scene, method), success in runs.items():
        window = 21 if scene == "FetchPickAndThrow" else 15
        smoothed = moving_average(success, window)
        curve = curves[(scene, method)]
        for quantile, column in ((50, "median"), (25, "q25"), (75, "q75")):
            np.testing.assert_allclose(np.percentile(smoothed, quantile, axis=0), curve[column], atol=1e-4,
                                       err_msg=f"{scene} {method} {column}")
        # A lighter smoothing does not give the paper's curve (unless the runs are flat zero).
        if curve["median"].max() > 0:
            assert np.abs(np.median(moving_average(success, 5), axis=0) - curve["median"]).mean() > 5e-3


def test_per_run_first_iterations_are_those_of_the_csv():
    listed = json.loads((FOLDER / "paper_runs.json").read_text())["first_iterations_per_run"]
    for (scene, method), success in runs_by_setting().items():
        iterations = np.arange(1, success.shape[1] + 1)
        for run, row in zip(success, listed[f"{scene} {method}"]):
            smoothed = moving_average(run)
            assert [first_reaching(iterations, smoothed, t) for t in (0.5, 0.8, 0.9)] == \
                [row["first_0.5"], row["first_0.8"], row["first_0.9"]], row["run"]
            assert row["final"] == run[-1]


def test_the_logged_losses_come_from_the_same_logs_as_the_success_runs():
    """paper_losses.csv was copied from the logs separately from paper_runs.csv: its success column must be theirs."""
    names = json.loads((FOLDER / "paper_runs.json").read_text())["settings"]
    runs = runs_by_setting()
    with open(FOLDER / "paper_losses.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    checked = set()
    for row in rows:
        key = (row["scene"], row["method"])
        k = names[f"{row['scene']} {row['method']}"]["runs"].index(row["run"])
        assert float(row["success"]) == runs[key][k, int(row["iteration"]) - 1], row
        for column in ("pi_q_loss", "pi_l2_loss", "q_loss"):
            assert np.isfinite(float(row[column])) and float(row[column]) >= 0, row
        assert float(row["pi_l2_loss"]) <= 1.0, row  # mean of squared tanh actions, times act_l2 = 1
        checked.add(row["run"])
    assert len(checked) == 10 and len(rows) == 10 * 198
