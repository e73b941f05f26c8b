"""The tables and pictures of three results pages, from the runs collected under results/:

    .venv/bin/python experiments/result_pages.py ablations         # results/ablations/ (δ_stop, the lattice)
    .venv/bin/python experiments/result_pages.py learned-distance  # results/learned_distance/ (LD-HGG, HGG, G-HGG)
    .venv/bin/python experiments/result_pages.py confirmation      # results/plus/confirm/ (plus against paper)

Each page is a list of comparisons of one scene: groups of runs, each a label, a method and where its runs lie
(a pattern under results/, as `ghgg collect` leaves them), and what the page judges them by (the paper's number, or
the issue's goal). Only finished runs count: one that has not reached its planned iterations is listed as under way,
and a group without finished runs as "not run yet", so a page can be made while its queue runs. For each comparison with runs: a picture (`ghgg compare groups`:
each group's smoothed median and band, the paper's curve of each method) and rows (its JSON). The numbers are those
of `ghgg summary`: the first iteration at which the 5-iteration centred moving average of the median over seeds
reaches a success rate; where the groups' seeds differ, the same numbers over the seeds every group has are given as
well, so that a setting of 2 seeds is read beside the reference's same 2 seeds. Writes FOLDER/<comparison>.png and
FOLDER/<page>.json, and (with --readme) the markdown tables between the markers of the page's README.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ghgg.analysis.compare import COMPARE_DPI, groups_figure
from ghgg.analysis.plots import save_figure
from ghgg.analysis.summary import load_run
from wall_clock import wall_clock  # a sibling script

BENCHMARK = "benchmarks/recipes_plus.json"
"""Under the results folder: the one benchmark run whose seconds per iteration price every run's iterations."""

THIRD_SEED_GAP = 40
"""The ablation issue's rule: a third seed where two seeds' first 0.8 differ by more than this many iterations."""
LATTICE_TOLERANCE = 0.15
"""The ablation issue's goal: a coarse lattice's first 0.8 within 15 % of the fine one's."""


@dataclass(frozen=True)
class Group:
    label: str
    pattern: str  # run directories, a glob under the results folder
    paper: str = ""  # what the paper (or the goal) says of this group, shown beside ours
    never_stopped: bool = False  # only the runs whose curriculum never stopped (a paper-recipe run that is plus's)


@dataclass(frozen=True)
class Comparison:
    name: str  # the picture's file name, without .png
    title: str
    groups: tuple[Group, ...]
    judge: Callable[[list[dict]], list[str]] | None = None  # verdict lines from the rows
    judge_common_seeds: bool = False  # judge the rows over the seeds every group has (settings against a reference)
    wall_clock: float | None = None  # also the groups' wall-clock to this success (experiments/wall_clock.py)
    wall_clock_goal: float | None = None  # the largest ratio of the last group's wall-clock to the first's
    paper_column: str = "paper"


@dataclass(frozen=True)
class Page:
    folder: str  # under the results folder: the pictures and the JSON
    readme: str  # under the results folder: the page whose tables lie between `start` and `end`
    comparisons: tuple[Comparison, ...]

    @property
    def start(self) -> str:
        return f"<!-- {self.folder} tables: experiments/result_pages.py -->"

    @property
    def end(self) -> str:
        return f"<!-- end of {self.folder} tables -->"


# ------------------------------------------------------------------------------------------------- verdicts

def _later(first: int | None) -> float:
    """A first iteration for ordering: never reached is later than any."""
    return math.inf if first is None else first


def _at(first: int | None) -> str:
    return "not reached" if first is None else str(first)


def _reaches(reach: float, first: int | None) -> str:
    return f"{reach:g} not reached" if first is None else f"{reach:g} at {first}"


def third_seed_lines(rows: list[dict], threshold: str = "first_0.8") -> list[str]:
    """The groups of two runs whose first 0.8 differ by more than THIRD_SEED_GAP iterations (or one never got there)."""
    lines = []
    for row in rows:
        firsts = [run[threshold] for run in row["runs"]]
        if len(firsts) == 2 and firsts != [None, None]:
            gap = abs(_later(firsts[0]) - _later(firsts[1]))
            if gap > THIRD_SEED_GAP:
                lines.append(f"{row['group']}: its two seeds reach 0.8 at {_at(firsts[0])} and {_at(firsts[1])}, "
                             f"more than {THIRD_SEED_GAP} apart: a third seed is due")
    return lines


def stop_order(rows: list[dict]) -> list[str]:
    """δ_stop: the paper's order is 0.3 before 0.9 and before never (its first row is 0.3)."""
    by_label = {row["group"]: row["first_0.8"] for row in rows}
    reference, *_ = by_label
    lines = []
    for other in [label for label in by_label if label.startswith(("0.9", "never"))]:
        holds = _later(by_label[reference]) < _later(by_label[other])
        lines.append(f"{reference} before {other}: {'holds' if holds else 'does not hold'} "
                     f"({_at(by_label[reference])} against {_at(by_label[other])})")
    return lines + third_seed_lines(rows)


def lattice_tolerance(rows: list[dict]) -> list[str]:
    """The lattice: each coarse lattice's first 0.8 no more than 15 % after the fine one's (the first row)."""
    fine, *coarse = rows
    lines = []
    for row in coarse:
        if fine["first_0.8"] is None or row["first_0.8"] is None:
            lines.append(f"{row['group']}: first 0.8 {_at(row['first_0.8'])}, the fine lattice's "
                         f"{_at(fine['first_0.8'])}: not comparable yet")
            continue
        change = row["first_0.8"] / fine["first_0.8"] - 1
        lines.append(f"{row['group']}: {row['first_0.8']} against {fine['first_0.8']} ({change:+.0%}): "
                     f"{'within' if change <= LATTICE_TOLERANCE else 'beyond'} {LATTICE_TOLERANCE:.0%}")
    return lines + third_seed_lines(rows)


def goal(label: str, *, reach: float | None = None, by: int | None = None, within_of: str | None = None,
         final: float | None = None) -> Callable[[list[dict]], list[str]]:
    """A verdict on group `label`: its median reaches `reach` (0.5, 0.8 or 0.9) by iteration `by` (or within `by`
    iterations of group `within_of`'s first), and ends at `final` or more."""
    key = "" if reach is None else f"first_{reach:g}"

    def judge(rows: list[dict]) -> list[str]:
        row = next((r for r in rows if r["group"] == label), None)
        if row is None:
            return [f"{label}: not run yet"]
        lines = []
        if reach is not None:
            lines += reached(row, within_of and next((r for r in rows if r["group"] == within_of), None))
        if final is not None:
            met = row["final"] is not None and row["final"] >= final
            lines.append(f"{label}: final {row['final']} at {row['iterations']} (goal ≥ {final:g}): "
                         f"{'met' if met else 'missed'}")
        return lines

    def reached(row: dict, reference: dict | None) -> list[str]:
        first, deadline = row[key], by
        if within_of is not None:
            deadline = None if reference is None or reference[key] is None else reference[key] + by
        if deadline is None:
            return [f"{label}: {_reaches(reach, first)} (no reference to judge it by)"]
        if first is not None and first <= deadline:
            return [f"{label}: {reach:g} at {first}, by {deadline}: met"]
        late = f"in {row['iterations']} iterations" if first is None else f"{first - deadline} iterations late"
        return [f"{label}: {_reaches(reach, first)}, goal {deadline}: missed ({late})"]

    return judge


def wall_clock_line(timing: dict, goal_ratio: float | None) -> str:
    """The last group's wall-clock to the threshold against the first's, at one benchmark run's seconds."""
    (reference, first), *_, (label, last) = timing["groups"].items()
    seconds = {name: "never" if g["median_seconds"] is None else f"{g['median_seconds'] / 3600:.2f} h"
               for name, g in ((reference, first), (label, last))}
    text = (f"wall-clock to {timing['threshold']:g} (the median run's iterations at the seconds of "
            f"results/{BENCHMARK}): {label} {seconds[label]} against the {reference}'s {seconds[reference]}")
    ratio = last["ratio"]
    text += "" if ratio is None else f", {ratio:.2f}×"
    if goal_ratio is None:
        return text
    met = ratio is not None and ratio <= goal_ratio
    return text + f" (goal ≤ {goal_ratio:g}×): {'met' if met else 'missed'}"


def goals(*judges: Callable[[list[dict]], list[str]]) -> Callable[[list[dict]], list[str]]:
    return lambda rows: list(dict.fromkeys(line for judge in judges for line in judge(rows)))  # "not run yet" once


# ------------------------------------------------------------------------------------------------- the pages

PICK = {"FetchPickObstacle": "pick_obstacle/finger_start/runs", "FetchPickNoObstacle": "pick_noobstacle/finger_start/runs"}

ABLATIONS = Page("ablations", "ablations/README.md", (
    Comparison("stop_FetchPushLabyrinth", "δ_stop on FetchPushLabyrinth (first 0.8)", (
        Group("0.3 (the paper's)", "labyrinth/runs/FetchPushLabyrinth-ghgg-s*", "165"),
        Group("0.6", "ablations/stop_0.6/runs/FetchPushLabyrinth-ghgg-s*", "177"),
        Group("0.9", "ablations/stop_0.9/runs/FetchPushLabyrinth-ghgg-s*", "252"),
        Group("never", "plus/confirm/runs/FetchPushLabyrinth-ghgg-s[01]", "269"),
    ), stop_order, judge_common_seeds=True),
    Comparison("lattice_FetchPushLabyrinth", "the lattice on FetchPushLabyrinth (first 0.8)", (
        Group("31×31×11 = 10,571 (the paper's)", "labyrinth/runs/FetchPushLabyrinth-ghgg-s*", "165"),
        Group("14×19×5 = 1,330", "ablations/lattice_1330/runs/FetchPushLabyrinth-ghgg-s*", "172"),
        Group("14×19×2 = 532", "ablations/lattice_532/runs/FetchPushLabyrinth-ghgg-s*", "179"),
    ), lattice_tolerance, judge_common_seeds=True),
    Comparison("lattice_FetchPickObstacle", "the lattice on FetchPickObstacle (first 0.8)", (
        Group("31×31×11 = 10,571 (the paper's)", f"{PICK['FetchPickObstacle']}/FetchPickObstacle-ghgg-s*", "90"),
        Group("11×15×9 = 1,485", "ablations/lattice_1485/runs/FetchPickObstacle-ghgg-s*", "74"),
        Group("3×10×4 = 120", "ablations/lattice_120/runs/FetchPickObstacle-ghgg-s*", "117"),
    ), lattice_tolerance, judge_common_seeds=True),
))


def _methods(scene: str, folder: str) -> tuple[Group, ...]:
    return (Group("HGG", f"{folder}/{scene}-hgg-s*"), Group("G-HGG", f"{folder}/{scene}-ghgg-s*"),
            Group("LD-HGG", f"learned_distance/runs/{scene}-ldhgg-s*"))


LEARNED_DISTANCE = Page("learned_distance", "learned_distance/README.md", (
    Comparison("FetchPickObstacle", "FetchPickObstacle, 200 iterations",
               _methods("FetchPickObstacle", PICK["FetchPickObstacle"]), goal("LD-HGG", reach=0.9, by=150)),
    Comparison("FetchPushLabyrinth", "FetchPushLabyrinth, 300 iterations",
               _methods("FetchPushLabyrinth", "labyrinth/runs"), goal("LD-HGG", reach=0.8, by=260)),
    Comparison("FetchPickNoObstacle", "FetchPickNoObstacle, 150 iterations",
               _methods("FetchPickNoObstacle", PICK["FetchPickNoObstacle"]),
               goal("LD-HGG", reach=0.9, by=10, within_of="HGG")),
))


def _recipes(scene: str, method: str, paper: str) -> tuple[Group, ...]:
    return (Group("paper recipe", f"{paper}/{scene}-{method}-s*"), Group("plus", f"plus/confirm/runs/{scene}-{method}-s*"))


def _same_runs(scene: str, paper: str) -> tuple[Group, ...]:
    """HGG where the paper recipe's curriculum never stops: plus, which differs only in never stopping, is the same
    run of each seed (results/plan.toml)."""
    return (Group("paper recipe", f"{paper}/{scene}-hgg-s*"),
            Group("plus = the paper recipe's runs that never stopped", f"{paper}/{scene}-hgg-s*", never_stopped=True))


CONTROL = "plus/paper_control/runs"  # on the pick scenes the paper recipe of the same code and machine
CONFIRMATION = Page("plus/confirm", "plus/README.md", (
    Comparison("FetchPickNoObstacle-ghgg", "FetchPickNoObstacle, G-HGG", _recipes("FetchPickNoObstacle", "ghgg", CONTROL),
               goal("plus", reach=0.9, by=51), wall_clock=0.9),
    Comparison("FetchPickObstacle-ghgg", "FetchPickObstacle, G-HGG", _recipes("FetchPickObstacle", "ghgg", CONTROL),
               goal("plus", reach=0.9, by=59), wall_clock=0.9),
    Comparison("FetchPushLabyrinth-ghgg", "FetchPushLabyrinth, G-HGG", _recipes("FetchPushLabyrinth", "ghgg",
                                                                              "labyrinth/runs"),
               goals(goal("plus", reach=0.8, by=82), goal("plus", reach=0.9, by=121, final=0.95)),
               wall_clock=0.9, wall_clock_goal=0.5),
    Comparison("FetchPickAndThrow-ghgg", "FetchPickAndThrow, G-HGG", _recipes("FetchPickAndThrow", "ghgg",
                                                                            "pick_and_throw/runs"),
               goal("plus", final=0.75)),
    Comparison("FetchPickNoObstacle-hgg", "FetchPickNoObstacle, HGG", _recipes("FetchPickNoObstacle", "hgg",
                                                                            PICK["FetchPickNoObstacle"])),
    *(Comparison(f"{scene}-hgg", f"{scene}, HGG", _same_runs(scene, paper)) for scene, paper in (
        ("FetchPickObstacle", PICK["FetchPickObstacle"]), ("FetchPushLabyrinth", "labyrinth/runs"),
        ("FetchPickAndThrow", "pick_and_throw/runs"))),
))

PAGES = {"ablations": ABLATIONS, "learned-distance": LEARNED_DISTANCE, "confirmation": CONFIRMATION}


# ------------------------------------------------------------------------------------------------- making them

def group_runs(results: Path, group: Group, seeds: set[int] | None = None) -> tuple[list[Path], list[str]]:
    """The group's finished runs (of `seeds`, if given), and a note for each unfinished one."""
    finished, left_out = [], []
    for path in sorted(Path(p) for p in glob.glob(str(results / group.pattern))):
        if not (path / "progress.csv").exists():
            continue
        run = load_run(path)
        if seeds is not None and run.seed not in seeds:
            continue
        done = int(run.iterations[-1]) if len(run.iterations) else 0
        if group.never_stopped and run.stop_iteration:
            left_out.append(f"{path.name} (its curriculum stopped at {run.stop_iteration}, so plus's run of this "
                             f"seed differs from it and is not made)")
        elif done >= run.planned_iterations:
            finished.append(path)
        else:
            left_out.append(f"{path.name} (under way: {done} of {run.planned_iterations})")
    return finished, left_out


def compare(results: Path, comparison: Comparison) -> dict:
    """The comparison's rows over every finished run, and over the seeds all its groups with runs share."""
    found = [(group, *group_runs(results, group)) for group in comparison.groups]
    present = [(group, runs) for group, runs, _ in found if runs]
    entry = {"name": comparison.name, "title": comparison.title,
             "not_run_yet": [g.label for g, runs, _ in found if not runs],
             "left_out": [note for _, _, notes in found for note in notes],
             "paper": {group.label: group.paper for group in comparison.groups if group.paper}}
    if not present:
        return {**entry, "rows": [], "common_seeds": [], "rows_common_seeds": [], "verdicts": [],
                "verdicts_over_common_seeds": comparison.judge_common_seeds, "figure": None}
    figure, rows = groups_figure([(group.label, runs) for group, runs in present])
    if len({tuple(runs) for _, runs in present}) < 2:  # a reference alone, or the same runs twice, is no picture
        figure = None
    common = set.intersection(*(set(row["seeds"]) for row in rows))
    if common and any(set(row["seeds"]) != common for row in rows):
        _, common_rows = groups_figure([(g.label, group_runs(results, g, common)[0]) for g, _ in present])
    else:
        common_rows = rows
    judged = common_rows if comparison.judge_common_seeds else rows
    verdicts = comparison.judge(judged) if comparison.judge and (common or not comparison.judge_common_seeds) else []
    if comparison.wall_clock is not None and len(present) > 1:
        entry["wall_clock"] = wall_clock({g.label: [load_run(r) for r in runs] for g, runs in present},
                                         json.loads((results / BENCHMARK).read_text()), comparison.wall_clock)
        verdicts.append(wall_clock_line(entry["wall_clock"], comparison.wall_clock_goal))
    return {**entry, "rows": rows, "common_seeds": sorted(common), "rows_common_seeds": common_rows,
            "verdicts": verdicts, "verdicts_over_common_seeds": comparison.judge_common_seeds, "figure": figure}


def _cell(value) -> str:
    return "–" if value is None else str(value)


def markdown(entry: dict, paper_column: str) -> str:
    lines = [f"### {entry['title']}", ""]
    if not entry["rows"]:
        left_out = f" Left out: {', '.join(entry['left_out'])}." if entry["left_out"] else ""
        return "\n".join(lines + [f"Not run yet: {', '.join(entry['not_run_yet'])}.{left_out}", ""])
    common = {row["group"]: row for row in entry["rows_common_seeds"]}
    same_seeds = entry["rows_common_seeds"] is not entry["rows"] and entry["common_seeds"]
    seeds_text = ", ".join(map(str, entry["common_seeds"]))
    header = ["group", "seeds", "iterations", "first 0.5", "first 0.8", "first 0.9", "final"]
    header += [f"first 0.8, seeds {seeds_text}"] if same_seeds else []
    header += ["each run: first 0.8 (stop)"] + ([paper_column] if entry["paper"] else [])
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in entry["rows"]:
        runs = ", ".join(f"s{run['seed']} {_cell(run['first_0.8'])} ({_cell(run['stop_iteration'])})"
                         for run in row["runs"])
        cells = [row["group"], ", ".join(map(str, row["seeds"])), row["iterations"], _cell(row["first_0.5"]),
                 _cell(row["first_0.8"]), _cell(row["first_0.9"]), _cell(row["final"])]
        cells += [_cell(common[row["group"]]["first_0.8"])] if same_seeds else []
        cells += [runs] + ([entry["paper"].get(row["group"], "")] if entry["paper"] else [])
        lines.append("| " + " | ".join(map(str, cells)) + " |")
    lines += [f"| {label} | not run yet |" + " |" * (len(header) - 2) for label in entry["not_run_yet"]]
    lines.append("")
    if entry["left_out"]:
        lines += [f"Left out: {', '.join(entry['left_out'])}.", ""]
    if entry["verdicts"]:
        over = f"over seeds {seeds_text}" if entry["verdicts_over_common_seeds"] else "over each group's seeds"
        lines += [f"Judged {over}:", *(f"- {verdict}" for verdict in entry["verdicts"]), ""]
    if entry["figure"] is not None:
        lines.append(f"![{entry['title']}]({entry['picture']})\n")
    return "\n".join(lines)


def replace_between(page: Path, start: str, end: str, text: str) -> None:
    """Replace what lies between the lines `start` and `end` of `page` with `text`."""
    content = page.read_text()
    if start not in content or end not in content:
        raise SystemExit(f"{page} has no lines {start!r} and {end!r}: add them where the tables go")
    before, rest = content.split(start, 1)
    page.write_text(f"{before}{start}\n{text}{end}{rest.split(end, 1)[1]}")


def make_page(name: str, results: Path, readme: bool) -> list[dict]:
    page = PAGES[name]
    out = results / page.folder
    out.mkdir(parents=True, exist_ok=True)
    entries, tables = [], []
    for comparison in page.comparisons:
        entry = compare(results, comparison)
        if entry["figure"] is not None:
            picture = out / f"{comparison.name}.png"
            save_figure(entry["figure"], picture, dpi=COMPARE_DPI)
            print(f"wrote {picture}")
            entry["picture"] = os.path.relpath(picture, (results / page.readme).parent)
        tables.append(markdown(entry, comparison.paper_column))
        entries.append({k: v for k, v in entry.items() if k != "figure"})
    (out / f"{name}.json").write_text(json.dumps(entries, indent=1) + "\n")
    print(f"wrote {out / name}.json")
    if readme:
        replace_between(results / page.readme, page.start, page.end, "\n".join(tables))
        print(f"wrote {results / page.readme}")
    return entries


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("page", choices=sorted(PAGES))
    parser.add_argument("--results", default="results", help="the results folder (default results)")
    parser.add_argument("--readme", action="store_true", help="also replace the tables in the page's README.md")
    args = parser.parse_args(argv)
    make_page(args.page, Path(args.results), args.readme)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
