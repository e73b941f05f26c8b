"""Does this checkout train exactly as another commit did? Tiny seeded runs of each method, and a resume.

For each method (HER, HGG, G-HGG) a tiny run is made twice, with the sources of COMMIT (checked out into a
temporary git worktree) and with this checkout's, and their progress.csv rows (timings aside) and final checkpoint
arrays are compared. Then a run made by COMMIT's code for 2 iterations is resumed by this checkout's for 2 more, and
compared with COMMIT's own 4-iteration run: an old run directory resumes bit for bit.

    .venv/bin/python experiments/same_results.py 1a5f1ed      # about 2 minutes on 2 cores

Prints one JSON object: for each comparison, whether rows and arrays are identical.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TIMINGS = {"wall_s", "sim_s", "update_s", "eval_s", "curriculum_s"}
TINY = ["--scene", "FetchPushLabyrinth", "--seed", "3", "--no-progress", "--threads", "1",
        "episodes_per_iteration=4", "rollout_batch=2", "updates_per_episode=5", "target_update_every=5",
        "warmup_steps=500", "eval_episodes=3", "normalizer_samples_per_episode=32", "agent.hidden_size=32",
        "agent.batch_size=16", "replay.capacity_episodes=6", "curriculum.pool_size=6", "curriculum.max_dis_samples=50",
        "curriculum.graph_shape=14x19x3"]


def train(source: Path, *args: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(source / "src")}
    subprocess.run([sys.executable, "-m", "ghgg.cli", "train", *args], env=env, check=True, cwd=source,
                   stdout=subprocess.DEVNULL)


def rows(run_dir: Path) -> list[dict[str, str]]:
    with open(run_dir / "progress.csv", newline="") as handle:
        return [{k: v for k, v in row.items() if k not in TIMINGS} for row in csv.DictReader(handle)]


def arrays(run_dir: Path) -> dict[str, np.ndarray]:
    out = {}
    for name in ("agent.npz", "curriculum.npz"):
        with np.load(run_dir / "checkpoint" / name, allow_pickle=False) as data:
            out.update({f"{name}:{key}": data[key] for key in data.files})
    return out


def same(a: Path, b: Path) -> dict[str, bool]:
    arrays_a, arrays_b = arrays(a), arrays(b)
    equal = {k: np.array_equal(arrays_a[k], arrays_b.get(k), equal_nan=arrays_a[k].dtype.kind == "f")
             for k in arrays_a}  # NaN is HER's "no max_dis" in curriculum.npz
    return {"rows": rows(a) == rows(b), "arrays": arrays_a.keys() == arrays_b.keys() and all(equal.values())}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("commit", help="the commit to compare with, e.g. the last one before a refactoring")
    args = parser.parse_args()
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(old), args.commit], check=True,
                       capture_output=True)
        try:
            for method in ("her", "hgg", "ghgg"):
                made = {}
                for name, source in (("old", old), ("new", ROOT)):
                    made[name] = Path(tmp) / f"{name}-{method}"
                    train(source, "--method", method, "--iterations", "4", "--run-dir", str(made[name]), *TINY)
                result[method] = same(made["old"], made["new"])
            resumed = Path(tmp) / "resumed-ghgg"
            train(old, "--method", "ghgg", "--iterations", "2", "--run-dir", str(resumed), *TINY)
            train(ROOT, "--resume", str(resumed), "--iterations", "4", "--no-progress", "--threads", "1")
            result["old run resumed"] = same(Path(tmp) / "old-ghgg", resumed)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old)], check=False,
                           capture_output=True)
    print(json.dumps({"commit": args.commit, **result}))
    return 0 if all(all(v.values()) for v in result.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
