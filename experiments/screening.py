"""The improved recipe's screening (results/plus/): each candidate against the paper recipe, seed by seed.

    .venv/bin/python experiments/screening.py [--screen runs/screen] [--out results/plus] [--readme PAGE]
                                              [--control paper_control]

Reads every run under SCREEN/<candidate>/ (or SCREEN/<candidate>/runs/, as `ghgg collect` leaves them). Each
candidate's run is put beside the control's run of the same scene and seed (SCREEN/<control>/: the paper recipe run
with the same code on the same machine), and each control run beside the committed paper-recipe G-HGG run of its
seed (`PAPER_RUNS`); a candidate run whose control has not been made has no reference. Writes OUT/screening.json
(one row per scene, candidate and seed), OUT/screening.md (the table results/plus/README.md shows) and
OUT/screening.png (a row of panels per candidate, a column per scene: the candidate's curves over the
control's of the same seeds, a line style per seed; the first row the control over the committed runs). The
numbers are those of each run's own test success, smoothed as in `ghgg.analysis.summary` (5-iteration centred
moving average), counted only up to the run's length, so a longer reference is read over the same iterations.
Beside them, the iteration at which the curriculum stopped (δ_stop), and, where `ghgg diagnose pick RUN` has been
saved as <candidate>/pick_diagnose_<run>.jsonl (as in results/plus/), the share of exploration episodes that lifted
the block over iterations 11-40 (`EARLY_LIFTS`): on FetchPickNoObstacle, how early the exploration first lifts is
what parts the runs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ghgg.analysis.plots import save_figure
from ghgg.analysis.report import replace_between_markers
from ghgg.analysis.summary import first_reaching, load_run, moving_average
from ghgg.runs.rundir import load_run_config

PAPER_RUNS = {"FetchPickNoObstacle": Path("results/pick_noobstacle/finger_start/runs"),
              "FetchPickObstacle": Path("results/pick_obstacle/finger_start/runs")}
GOALS = {"FetchPickNoObstacle": 51, "FetchPickObstacle": 59}
"""The recipe's goal: 0.9 by half the paper recipe's first 0.9 here (102 and 117 in the paper; 99 and 121 ours)."""
THRESHOLDS = (0.5, 0.9)
AT = (40, 60, 80, 100)
EARLY_LIFTS = (11, 40)
"""Iterations over which the exploration's lifts are averaged (`ghgg diagnose pick`'s `lifted`)."""
NOT_CANDIDATES = ("confirm",)
"""Folders beside the candidates' that hold other runs: the chosen recipe's confirmation (results/plus/confirm/)."""
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e")
STYLES = ("-", "--", ":")
TABLE_START = "<!-- screening table: experiments/screening.py --out results/plus --readme results/plus/README.md -->"
TABLE_END = "<!-- end of screening table -->"


def read(run_dir: Path, length: int | None = None) -> dict:
    run = load_run(run_dir)
    iterations, success = np.asarray(run.iterations), np.asarray(run.test_success, float)
    if length is not None:
        keep = iterations <= length
        iterations, success = iterations[keep], success[keep]
    smooth = moving_average(success)
    row = {"iterations": int(iterations[-1]) if len(iterations) else 0}
    for threshold in THRESHOLDS:
        row[f"first_{threshold:g}"] = first_reaching(iterations, smooth, threshold)
    row["stopped_at"] = run.stop_iteration if 0 < run.stop_iteration <= row["iterations"] else None
    for at in AT:
        row[f"at_{at}"] = round(float(smooth[at - 1]), 2) if len(smooth) >= at else None
    row["early_lifts"] = early_lifts(run_dir, row["iterations"])
    row["curve"] = (iterations, smooth)
    return row


def early_lifts(run_dir: Path, length: int) -> float | None:
    """Mean share of the exploration episodes that lifted the block over `EARLY_LIFTS`, from the run's saved
    `ghgg diagnose pick` lines; None without them or when the run is shorter."""
    folder = run_dir.parent.parent if run_dir.parent.name == "runs" else run_dir.parent
    path = folder / f"pick_diagnose_{run_dir.name}.jsonl"
    first, last = EARLY_LIFTS
    if not path.is_file() or length < last:
        return None
    lifted = [row["lifted"] for row in map(json.loads, path.read_text().splitlines())
              if first <= row["iteration"] <= last]
    return round(float(np.mean(lifted)), 2) if len(lifted) == last - first + 1 else None


def run_dirs(candidate_dir: Path) -> list[Path]:
    runs = candidate_dir / "runs" if (candidate_dir / "runs").is_dir() else candidate_dir  # collected or not
    return sorted(p for p in runs.iterdir() if (p / "progress.csv").is_file()) if runs.is_dir() else []


def screening(screen: Path, control: str = "paper_control") -> list[dict]:
    controls = {run_dir.name: run_dir for run_dir in run_dirs(screen / control)}
    rows = []
    for candidate_dir in sorted(p for p in screen.iterdir() if p.is_dir() and p.name not in NOT_CANDIDATES):
        for run_dir in run_dirs(candidate_dir):
            config, scene = load_run_config(run_dir)
            candidate = read(run_dir)
            if not candidate["iterations"]:
                continue
            if candidate_dir.name == control:
                reference, reference_dir = "committed", PAPER_RUNS[scene.name] / run_dir.name
            else:
                reference, reference_dir = "control", controls.get(run_dir.name)
            theirs = read(reference_dir, length=candidate["iterations"]) if reference_dir else None
            rows.append({"scene": scene.name, "candidate": candidate_dir.name, "seed": config.seed,
                         "reference": reference if theirs else None, "ours": candidate, "theirs": theirs})
    return rows


def markdown(rows: list[dict]) -> str:
    def cell(value) -> str:
        return "–" if value is None else str(value)

    first, last = EARLY_LIFTS
    lines = ["| scene | candidate | seed | iterations | reference | first 0.5 (reference) | first 0.9 (reference) | "
             "goals stopped at (reference) | " + " | ".join(f"at {at} (reference)" for at in AT)
             + f" | block lifted in exploration, {first}–{last} (reference) |",
             "|---" * (9 + len(AT)) + "|"]
    for row in rows:
        ours, theirs = row["ours"], row["theirs"] or {}
        lines.append(f"| {row['scene']} | {row['candidate']} | {row['seed']} | {ours['iterations']} | "
                     f"{row['reference'] or 'none yet'} | "
                     + " | ".join(f"{cell(ours[k])} ({cell(theirs.get(k))})"
                                  for k in [f"first_{t:g}" for t in THRESHOLDS] + ["stopped_at"]
                                  + [f"at_{a}" for a in AT] + ["early_lifts"]) + " |")
    return "\n".join(lines) + "\n"


def figure(rows: list[dict], control: str = "paper_control") -> Figure:
    """One row of panels per candidate, one column per scene: the candidate's seeds in colour over the control's in
    grey; the first row is the control over the committed paper-recipe runs (light grey)."""
    scenes = sorted({row["scene"] for row in rows})
    candidates = [control] + sorted({row["candidate"] for row in rows} - {control})
    fig = Figure(figsize=(5.2 * len(scenes), 2.3 * len(candidates)), layout="constrained")
    axes = fig.subplots(len(candidates), len(scenes), squeeze=False, sharex="col", sharey=True)
    controls = {(row["scene"], row["seed"]): row for row in rows if row["candidate"] == control}
    for candidate, panel_row in zip(candidates, axes):
        for scene, ax in zip(scenes, panel_row):
            for row in (r for r in rows if r["scene"] == scene and r["candidate"] == candidate):
                style = STYLES[row["seed"] % len(STYLES)]
                if candidate == control:
                    if row["reference"] == "committed":
                        ax.plot(*row["theirs"]["curve"], color="#bdbdbd", linestyle=style, linewidth=1.0,
                                label=f"committed, seed {row['seed']}")
                    colour = "#444444"
                else:
                    reference = controls.get((scene, row["seed"]))
                    if reference is not None:
                        ax.plot(*reference["ours"]["curve"], color="#9e9e9e", linestyle=style, linewidth=1.0,
                                label=f"{control}, seed {row['seed']}")
                    colour = COLORS[candidates.index(candidate) % len(COLORS)]
                ax.plot(*row["ours"]["curve"], color=colour, linestyle=style, linewidth=1.6,
                        label=f"{candidate}, seed {row['seed']}")
            ax.axvline(GOALS[scene], color="#444444", linewidth=0.8, linestyle=(0, (1, 2)))
            ax.axhline(0.9, color="#444444", linewidth=0.6, linestyle=(0, (1, 2)))
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
            if ax.lines[2:]:  # more than the two dotted goal lines: this scene has runs of the candidate
                ax.legend(fontsize=6, loc="upper left")
            else:
                ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center", va="center", color="#777777")
            if candidate == candidates[0]:
                ax.set_title(f"{scene} (dotted: 0.9 by iteration {GOALS[scene]})", fontsize=10)
            if candidate == candidates[-1]:
                ax.set_xlabel("iteration")
        panel_row[0].set_ylabel(f"{candidate}\ntest success", fontsize=8)
    fig.suptitle("G-HGG screening: each candidate (colour) over the paper-recipe control of its seeds (grey); "
                 "5-iteration moving average", fontsize=10)
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--screen", default="runs/screen", help="the screening runs, one folder per candidate")
    parser.add_argument("--out", default="out/plus", help="where screening.{json,md,png} go")
    parser.add_argument("--readme", help="a page whose table between the screening table's markers is replaced")
    parser.add_argument("--control", default="paper_control",
                        help="the candidate folder that holds the paper recipe's runs, each candidate's reference")
    args = parser.parse_args(argv)
    rows = screening(Path(args.screen), args.control)
    if not rows:
        raise SystemExit(f"screening: no runs under {args.screen}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plain = [{**row, "ours": {k: v for k, v in row["ours"].items() if k != "curve"},
              "theirs": row["theirs"] and {k: v for k, v in row["theirs"].items() if k != "curve"}} for row in rows]
    (out / "screening.json").write_text(json.dumps(plain, indent=1) + "\n")
    (out / "screening.md").write_text(markdown(rows))
    save_figure(figure(rows, args.control), out / "screening.png")
    for name in ("screening.json", "screening.md", "screening.png"):
        print(f"wrote {out / name}")
    if args.readme:
        try:
            replace_between_markers(args.readme, TABLE_START, TABLE_END, markdown(rows))
        except ValueError as error:
            raise SystemExit(f"screening: {error}") from None
        print(f"wrote {args.readme}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
