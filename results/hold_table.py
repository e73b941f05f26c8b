"""The hold table of a pick scene's README, from the files `pick_diagnose.py` wrote.

    python results/hold_table.py results/pick_obstacle/finger_start/pick_diagnose_*.jsonl

Prints a Markdown table: per file (one run) the mean share of exploration episodes in which the block was held,
over bins of iterations, then where that run's failed episodes left the block over its last bin.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

BINS = [(1, 10), (11, 20), (21, 30), (31, 40), (41, 50), (51, 60), (61, 80), (81, 100), (101, 150), (151, 200)]


def bin_means(rows: list[dict], key: str, bins: list[tuple[int, int]]) -> list[float | None]:
    """The mean of `key` over the rows whose iteration falls in each bin (None for a bin with none)."""
    means = []
    for first, last in bins:
        values = [row[key] for row in rows if first <= row["iteration"] <= last]
        means.append(float(np.mean(values)) if values else None)
    return means


def failed_ends(rows: list[dict], first: int, last: int) -> dict[str, float]:
    """Where failed episodes left the block, averaged over iterations first..last that had a failed episode."""
    kept = [row["failed_ends"] for row in rows if first <= row["iteration"] <= last
            and row["failed_ends"]["untouched"] is not None]
    return {name: float(np.mean([ends[name] for ends in kept])) for name in kept[0]} if kept else {}


def percent(value: float | None) -> str:
    return "–" if value is None else f"{100 * value:.0f} %"


def read_rows(path: Path) -> list[dict]:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    if not rows:
        raise SystemExit(f"{path} holds no rows: is it a pick_diagnose.py output?")
    return rows


def table(paths: list[Path], bins: list[tuple[int, int]] = BINS) -> str:
    runs = {path: read_rows(path) for path in paths}
    ends_names = list(next(iter(runs.values()))[0]["failed_ends"])  # as pick_diagnose.py names them
    last_bin = f"{bins[-1][0]}–{bins[-1][1]}"
    header = ["run", *(f"{a}–{b}" for a, b in bins), *(f"failed {last_bin}: {name}" for name in ends_names)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for path, rows in runs.items():
        ends = failed_ends(rows, *bins[-1])
        cells = [path.stem.removeprefix("pick_diagnose_"), *map(percent, bin_means(rows, "held", bins)),
                 *(percent(ends.get(name)) for name in ends_names)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", type=Path, nargs="+", help="pick_diagnose.py outputs (JSON lines), one per run")
    print(table(parser.parse_args().files))


if __name__ == "__main__":
    main()
