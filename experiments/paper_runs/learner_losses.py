"""Our learner's losses beside the authors' logs: the actor loss -Q(o, g, pi) + mean(pi^2) and the critic's TD
loss per iteration, for the settings whose logs are in paper_losses.csv.

    python experiments/paper_runs/learner_losses.py   # writes results/paper_runs/learner_losses.png, prints JSON

The authors' logs hold sums over an iteration's 1,000 updates; paper_losses.csv has them divided by 1,000
(per-update means, from iteration 3, the first with a full iteration of updates). Ours are the means that
progress.csv logs. Where the two learners see the same kind of data, the curves should lie on each other.
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ghgg.runs.rundir import read_progress  # noqa: E402

RESULTS = Path(__file__).resolve().parents[2] / "results"
HERE = RESULTS / "paper_runs"  # the authors' losses and the picture
SETTINGS = (  # (scene, method, our run directories)
    ("FetchPickNoObstacle", "her", ["pick_noobstacle/runs/FetchPickNoObstacle-her-s0"]),
    ("FetchPickNoObstacle", "hgg", [f"pick_noobstacle/runs/FetchPickNoObstacle-hgg-s{s}" for s in range(3)]),
    ("FetchPickNoObstacle", "ghgg", ["pick_noobstacle/runs/FetchPickNoObstacle-ghgg-s0",
                                     "pick_noobstacle/runs/FetchPickNoObstacle-ghgg-s1"]),
    ("FetchPickObstacle", "hgg", [f"pick_obstacle/runs/FetchPickObstacle-hgg-s{s}" for s in range(2)]),
    ("FetchPickObstacle", "ghgg", [f"pick_obstacle/runs/FetchPickObstacle-ghgg-s{s}" for s in range(2)]),
)
NAMES = {"her": "HER", "hgg": "HGG", "ghgg": "G-HGG"}
WINDOW = (10, 45)  # iterations compared in the JSON: after the first updates, before any run of either side scores


def authors_runs() -> dict[tuple[str, str], dict[str, dict[str, np.ndarray]]]:
    """(scene, method) -> run -> columns (iteration, actor, critic) from paper_losses.csv."""
    rows: dict[tuple[str, str], dict[str, list]] = defaultdict(lambda: defaultdict(list))
    with open(HERE / "paper_losses.csv", newline="") as f:
        for r in csv.DictReader(f):
            rows[(r["scene"], r["method"])][r["run"]].append(
                (int(r["iteration"]), float(r["pi_q_loss"]) + float(r["pi_l2_loss"]), float(r["q_loss"])))
    return {key: {run: dict(zip(("iteration", "actor", "critic"), np.array(v).T)) for run, v in runs.items()}
            for key, runs in rows.items()}


def our_run(run_dir: Path) -> dict[str, np.ndarray]:
    """Columns (iteration, actor, critic) of one of our runs' progress.csv, iterations with updates."""
    progress = read_progress(run_dir)
    updated = np.isfinite(progress["actor_loss"])
    return {"iteration": progress["iteration"][updated], "actor": progress["actor_loss"][updated],
            "critic": progress["critic_loss"][updated]}


def window_mean(run: dict[str, np.ndarray], column: str) -> float:
    inside = (run["iteration"] >= WINDOW[0]) & (run["iteration"] <= WINDOW[1])
    return float(np.mean(run[column][inside]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=HERE / "learner_losses.png")
    args = parser.parse_args()
    authors = authors_runs()
    fig, axes = plt.subplots(len(SETTINGS), 2, figsize=(11, 2.6 * len(SETTINGS)), squeeze=False)
    report = []
    for row, (scene, method, dirs) in enumerate(SETTINGS):
        theirs = authors.get((scene, method), {})
        ours = {d.split("/")[-1]: our_run(RESULTS / d) for d in dirs if (RESULTS / d / "progress.csv").exists()}
        for col, (column, label) in enumerate((("actor", "actor loss  −Q(o,g,π) + mean π²"),
                                               ("critic", "critic loss (TD, per update)"))):
            ax = axes[row, col]
            for i, run in enumerate(theirs.values()):
                ax.plot(run["iteration"], run[column], color="0.35", lw=1.0, ls="--",
                        label=f"authors ({len(theirs)} run{'s' if len(theirs) > 1 else ''})" if i == 0 else None)
            for i, (name, run) in enumerate(ours.items()):
                ax.plot(run["iteration"], run[column], color=f"C{i}", lw=1.2, label=f"ours, seed {name[-1]}")
            ax.set_title(f"{scene} · {NAMES[method]} — {label}", fontsize=9)
            ax.set_xlim(0, 200)
            ax.grid(alpha=0.3)
            if row == len(SETTINGS) - 1:
                ax.set_xlabel("iteration")
            if col == 0:
                ax.legend(fontsize=7, loc="lower right")
        report.append({
            "scene": scene, "method": method, "window": list(WINDOW),
            "actor_loss_mean": {"authors": [round(window_mean(r, "actor"), 3) for r in theirs.values()],
                                "ours": [round(window_mean(r, "actor"), 3) for r in ours.values()]},
            "critic_loss_mean": {"authors": [round(window_mean(r, "critic"), 4) for r in theirs.values()],
                                 "ours": [round(window_mean(r, "critic"), 4) for r in ours.values()]},
        })
    fig.suptitle("Our learner beside the authors' logs (zhenshan-bing/G-HGG figures/*/progress.csv)", fontsize=10)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
