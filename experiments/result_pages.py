"""The tables and pictures of three results pages, from the runs collected under results/:

    .venv/bin/python experiments/result_pages.py ablations         # results/ablations/ (δ_stop, the lattice)
    .venv/bin/python experiments/result_pages.py learned-distance  # results/learned_distance/ (LD-HGG, HGG, G-HGG)
    .venv/bin/python experiments/result_pages.py confirmation      # results/plus/confirm/ (plus against paper)

Each page is a list of comparisons of one scene: groups of runs, each a label and where its runs lie (a pattern
under results/, as `ghgg collect` leaves them), and what the page judges them by (the paper's number, or the
issue's goal). Only finished runs count: one that has not reached its planned iterations is listed as left out,
and a group without finished runs as "not run yet", so a page can be made while its queue runs. For each comparison
with runs: a picture (`ghgg compare groups`: each group's smoothed median and band, the paper's curve of each
method) and rows (its JSON). The numbers are those of `ghgg summary`: the first iteration at which the 5-iteration
centred moving average of the median over seeds reaches a success rate, "not by N" where it does not within the N
iterations every run of the group completed. Where the groups' seeds differ, the first 0.8 over the seeds every
group has is given as well, and the ablations' orderings are judged on those, so that a setting of 2 seeds is read
beside the reference's same 2 seeds; a goal is judged on the group's own seeds. Writes FOLDER/<comparison>.png and
FOLDER/<page>.json, and (with --readme) the markdown tables between the markers of the page's README.
"""

from __future__ import annotations

import argparse
import csv
import functools
import glob
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ghgg.analysis.compare import COMPARE_DPI, groups_figure
from ghgg.analysis.plots import save_figure
from ghgg.analysis.report import replace_between_markers
from ghgg.analysis.summary import load_run
from ghgg.runs.rundir import RunDirectoryError
from wall_clock import missing_cases, wall_clock  # a sibling script

BENCHMARK = "benchmarks/recipes_plus.json"
"""Under the results folder: the one benchmark run whose seconds per iteration price every run's iterations."""
THIRD_SEED_GAP = 40
"""The ablation issue's rule: a third seed where two seeds' first 0.8 differ by more than this many iterations."""
LATTICE_TOLERANCE = 0.15
"""The ablation issue's goal: a coarse lattice's first 0.8 at most 15 % after the fine one's."""

Rows = list[dict]
Judge = Callable[[Rows, Rows], list[str]]  # (each group's own rows, the rows over the common seeds) -> verdicts


@dataclass(frozen=True)
class Group:
    label: str
    pattern: str  # run directories, a glob under the results folder
    paper: str = ""  # what the paper says of this group, shown beside ours
    never_stopped: bool = False  # only the runs whose curriculum never stopped (a paper-recipe run that is plus's)


@dataclass(frozen=True)
class Comparison:
    name: str  # the picture's file name, without .png
    title: str
    groups: tuple[Group, ...]
    judge: Judge | None = None
    notes: Callable[[dict[str, list[Path]]], list[str]] | None = None  # lines read from the runs of each group label
    wall_clock: float | None = None  # also the groups' wall-clock to this success (experiments/wall_clock.py)
    wall_clock_goal: float | None = None  # the largest ratio of the last group's wall-clock to the first's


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


def _at(first: int | None, iterations: int) -> str:
    return f"not by {iterations}" if first is None else str(first)


def _row(rows: Rows, label: str) -> dict | None:
    return next((row for row in rows if row["group"] == label), None)


def third_seed_lines(rows: Rows) -> list[str]:
    """The groups of two runs whose first 0.8 differ by more than THIRD_SEED_GAP iterations (or one never got there)."""
    lines = []
    for row in rows:
        firsts = [run["first_0.8"] for run in row["runs"]]
        if len(firsts) == 2 and firsts != [None, None] and abs(_later(firsts[0]) - _later(firsts[1])) > THIRD_SEED_GAP:
            lines.append(f"{row['group']}: its two seeds reach 0.8 at {_at(firsts[0], row['iterations'])} and "
                         f"{_at(firsts[1], row['iterations'])}, more than {THIRD_SEED_GAP} apart: a third seed is due")
    return lines


def _seeds(rows: Rows) -> str:
    return ", ".join(map(str, rows[0]["seeds"])) if rows else ""


def _against(reference: str, without: str, verdicts: Callable[[dict, Rows], list[str]]) -> Judge:
    """A judge of the settings against the group `reference` over the common seeds (`verdicts(its row, the rows)`),
    then the third seeds each setting's own runs call for."""
    def judge(rows: Rows, common: Rows) -> list[str]:
        first = _row(common, reference)
        lines = [f"{reference}: not run yet, so {without}"] if first is None else verdicts(first, common)
        return lines + third_seed_lines(rows)
    return judge


def stop_order(reference: str) -> Judge:
    """δ_stop: the paper's order is `reference` (0.3) before 0.9 and before never, over the common seeds."""
    def verdicts(first: dict, common: Rows) -> list[str]:
        lines = []
        for other in (row for row in common if row["group"].startswith(("0.9", "never"))):
            holds = _later(first["first_0.8"]) < _later(other["first_0.8"])
            lines.append(f"{reference} before {other['group']} (seeds {_seeds(common)}): "
                         f"{'holds' if holds else 'does not hold'} ({_at(first['first_0.8'], first['iterations'])} "
                         f"against {_at(other['first_0.8'], other['iterations'])})")
        return lines
    return _against(reference, "no order to judge", verdicts)


def lattice_tolerance(reference: str) -> Judge:
    """The lattice: each coarse lattice's first 0.8 at most 15 % after the fine one's (`reference`), common seeds."""
    def verdicts(fine: dict, common: Rows) -> list[str]:
        lines = []
        for row in (r for r in common if r["group"] != reference):
            ours, theirs = row["first_0.8"], fine["first_0.8"]
            text = (f"{row['group']} (seeds {_seeds(common)}): {_at(ours, row['iterations'])} against "
                    f"{_at(theirs, fine['iterations'])}")
            if ours is None and theirs is None:
                lines.append(f"{text}: neither reaches 0.8")
            elif ours is None or theirs is None:
                lines.append(f"{text}: {'beyond' if ours is None else 'within'} {LATTICE_TOLERANCE:.0%}")
            else:
                within = ours <= theirs * (1 + LATTICE_TOLERANCE)
                lines.append(f"{text} ({ours / theirs - 1:+.1%}): {'within' if within else 'beyond'} "
                             f"{LATTICE_TOLERANCE:.0%}")
        return lines
    return _against(reference, "nothing to judge against", verdicts)


def stop_points(never: str, fractions: tuple[float, ...]) -> Callable[[dict[str, list[Path]]], list[str]]:
    """Where a never-stopping run's close fraction first exceeds each δ_stop: a run of that δ_stop and seed, made
    with the same code on the same machine, is the never-stopping run up to there (and all of it if never)."""
    def notes(runs: dict[str, list[Path]]) -> list[str]:
        lines = []
        for run_dir in runs.get(never, []):
            with open(run_dir / "progress.csv", newline="") as handle:
                close = [(int(row["iteration"]), float(row["close_fraction"])) for row in csv.DictReader(handle)]
            firsts = [next((i for i, value in close if value > fraction), None) for fraction in fractions]
            where = ", ".join(f"{fraction:g} at {_at(first, len(close))}" for fraction, first in zip(fractions, firsts))
            lines.append(f"{never}, seed {_load(run_dir).seed}: its close fraction first exceeds {where}; until "
                         f"then the run of that δ_stop and seed is this one")
        return lines
    return notes


def goal(label: str, *, reach: float | None = None, by: int | None = None, within_of: str | None = None,
         final: float | None = None) -> Judge:
    """A verdict on group `label`, over its own seeds: its median reaches `reach` (0.5, 0.8 or 0.9) by iteration `by`
    (or within `by` iterations of group `within_of`'s first), and ends at `final` or more."""
    key = "" if reach is None else f"first_{reach:g}"

    def reached(row: dict, reference: dict | None) -> str:
        first, deadline = row[key], by
        if within_of is not None:
            deadline = None if reference is None or reference[key] is None else reference[key] + by
        text = f"{label}: {reach:g} {'at ' + str(first) if first is not None else 'not by ' + str(row['iterations'])}"
        if deadline is None:
            return f"{text} (no reference to judge it by)"
        if first is not None and first <= deadline:
            return f"{text}, by {deadline}: met"
        return f"{text}, goal {deadline}: missed" + ("" if first is None else f" ({first - deadline} iterations late)")

    def judge(rows: Rows, common: Rows) -> list[str]:
        row = _row(rows, label)
        if row is None:
            return [f"{label}: not run yet"]
        lines = [] if reach is None else [reached(row, within_of and _row(rows, within_of))]
        if final is not None:
            met = row["final"] is not None and row["final"] >= final
            lines.append(f"{label}: final {row['final']} at {row['iterations']} (goal ≥ {final:g}): "
                         f"{'met' if met else 'missed'}")
        return lines

    return judge


def goals(*judges: Judge) -> Judge:
    return lambda rows, common: list(dict.fromkeys(line for judge in judges for line in judge(rows, common)))


def wall_clock_line(timing: dict, lengths: dict[str, int], goal_ratio: float | None) -> str:
    """The last group's wall-clock to the threshold against the first's, at one benchmark run's seconds."""
    (reference, first), *_, (label, last) = timing["groups"].items()
    seconds = {name: f"not within its {lengths[name]} iterations" if g["median_seconds"] is None
               else f"{g['median_seconds'] / 3600:.2f} h" for name, g in ((reference, first), (label, last))}
    text = (f"wall-clock to {timing['threshold']:g} (the median run's iterations at the seconds of "
            f"results/{BENCHMARK}): {label} {seconds[label]} against the {reference}'s {seconds[reference]}")
    if last["ratio"] is None:
        return text + ("" if goal_ratio is None else ": not comparable")
    text += f", {last['ratio']:.2f}×"
    return text if goal_ratio is None else f"{text} (goal ≤ {goal_ratio:g}×): " \
                                           f"{'met' if last['ratio'] <= goal_ratio else 'missed'}"


# ------------------------------------------------------------------------------------------------- the pages

PICK = {"FetchPickObstacle": "pick_obstacle/finger_start/runs",
        "FetchPickNoObstacle": "pick_noobstacle/finger_start/runs"}
STOP_REFERENCE, FINE_LATTICE = "0.3 (the paper's)", "31×31×11 = 10,571 (the paper's)"

ABLATIONS = Page("ablations", "ablations/README.md", (
    Comparison("stop_FetchPushLabyrinth", "δ_stop on FetchPushLabyrinth (first 0.8)", (
        Group(STOP_REFERENCE, "labyrinth/runs/FetchPushLabyrinth-ghgg-s*", "165"),
        Group("0.6", "ablations/stop_0.6/runs/FetchPushLabyrinth-ghgg-s*", "177"),
        Group("0.9", "ablations/stop_0.9/runs/FetchPushLabyrinth-ghgg-s*", "252"),
        Group("never", "plus/confirm/runs/FetchPushLabyrinth-ghgg-s*", "269"),
    ), stop_order(STOP_REFERENCE), notes=stop_points("never", (0.6, 0.9))),
    Comparison("lattice_FetchPushLabyrinth", "the lattice on FetchPushLabyrinth (first 0.8)", (
        Group(FINE_LATTICE, "labyrinth/runs/FetchPushLabyrinth-ghgg-s*", "165"),
        Group("14×19×5 = 1,330", "ablations/lattice_1330/runs/FetchPushLabyrinth-ghgg-s*", "172"),
        Group("14×19×2 = 532", "ablations/lattice_532/runs/FetchPushLabyrinth-ghgg-s*", "179"),
    ), lattice_tolerance(FINE_LATTICE)),
    Comparison("lattice_FetchPickObstacle", "the lattice on FetchPickObstacle (first 0.8)", (
        Group(FINE_LATTICE, f"{PICK['FetchPickObstacle']}/FetchPickObstacle-ghgg-s*", "90"),
        Group("11×15×9 = 1,485", "ablations/lattice_1485/runs/FetchPickObstacle-ghgg-s*", "74"),
        Group("3×10×4 = 120", "ablations/lattice_120/runs/FetchPickObstacle-ghgg-s*", "117"),
    ), lattice_tolerance(FINE_LATTICE)),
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
    return (Group("paper recipe", f"{paper}/{scene}-{method}-s*"),
            Group("plus", f"plus/confirm/runs/{scene}-{method}-s*"))


HGG_NEVER_STOPPED = {"FetchPickObstacle": PICK["FetchPickObstacle"], "FetchPushLabyrinth": "labyrinth/runs",
                     "FetchPickAndThrow": "pick_and_throw/runs"}
"""Where no paper-recipe HGG run ever stopped: plus, which differs only in never stopping, is the same run of each
seed (results/plan.toml; tests/test_confirmation_plan.py holds the committed runs to it)."""


def _same_runs(scene: str, paper: str) -> tuple[Group, ...]:
    return (Group("paper recipe", f"{paper}/{scene}-hgg-s*"),
            Group("plus = the paper recipe's runs that never stopped", f"{paper}/{scene}-hgg-s*", never_stopped=True))


CONTROL = "plus/paper_control/runs"  # on the pick scenes the paper recipe of the same code and machine
CONFIRMATION = Page("plus/confirm", "plus/README.md", (
    Comparison("FetchPickNoObstacle-ghgg", "FetchPickNoObstacle, G-HGG",
               _recipes("FetchPickNoObstacle", "ghgg", CONTROL), goal("plus", reach=0.9, by=51), wall_clock=0.9),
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
    *(Comparison(f"{scene}-hgg", f"{scene}, HGG", _same_runs(scene, paper))
      for scene, paper in HGG_NEVER_STOPPED.items()),
))

PAGES = {"ablations": ABLATIONS, "learned-distance": LEARNED_DISTANCE, "confirmation": CONFIRMATION}


# ------------------------------------------------------------------------------------------------- making them

_load = functools.lru_cache(maxsize=None)(load_run)


def group_runs(results: Path, group: Group, seeds: set[int] | None = None) -> tuple[list[Path], list[str]]:
    """The group's finished runs (of `seeds`, if given), and a note for each run left out."""
    finished, left_out = [], []
    for path in sorted(Path(p) for p in glob.glob(str(results / group.pattern))):
        try:
            run = _load(path)
        except RunDirectoryError as error:
            left_out.append(f"{path.name} (unreadable: {error})")
            continue
        if seeds is not None and run.seed not in seeds:
            continue
        done = len(run.iterations)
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
    notes = [f"{group.label}: {note}" for group, _, group_notes in found for note in group_notes]
    entry = {"name": comparison.name, "title": comparison.title,
             "not_run_yet": [g.label for g, runs, _ in found if not runs], "left_out": list(dict.fromkeys(notes)),
             "paper": {group.label: group.paper for group in comparison.groups if group.paper},
             "rows": [], "common_seeds": [], "rows_common_seeds": [], "same_seeds": True, "verdicts": [],
             "figure": None}
    if not present:
        entry["verdicts"] = comparison.judge([], []) if comparison.judge else []
        return entry
    figure, rows = groups_figure([(group.label, runs) for group, runs in present])
    if len({tuple(runs) for _, runs in present}) < 2:  # a reference alone, or the same runs twice, is no picture
        figure = None
    common = set.intersection(*(set(row["seeds"]) for row in rows))
    same_seeds = all(set(row["seeds"]) == common for row in rows)
    common_rows = rows
    if common and not same_seeds:
        _, common_rows = groups_figure([(g.label, group_runs(results, g, common)[0]) for g, _ in present])
    verdicts = comparison.judge(rows, common_rows if common else []) if comparison.judge else []
    if comparison.notes is not None:
        verdicts += comparison.notes({group.label: runs for group, runs in present})
    if comparison.wall_clock is not None and len(present) > 1:
        benchmark = json.loads((results / BENCHMARK).read_text())
        timed = {g.label: [_load(r) for r in runs] for g, runs in present}
        if missing := missing_cases(timed, benchmark):
            verdicts.append(f"wall-clock: results/{BENCHMARK} has no case {', '.join(missing)}")
        else:
            entry["wall_clock"] = wall_clock(timed, benchmark, comparison.wall_clock)
            lengths = {row["group"]: row["iterations"] for row in rows}
            verdicts.append(wall_clock_line(entry["wall_clock"], lengths, comparison.wall_clock_goal))
    return {**entry, "rows": rows, "common_seeds": sorted(common), "rows_common_seeds": common_rows,
            "same_seeds": same_seeds, "verdicts": verdicts, "figure": figure}


def _cell(value) -> str:
    return "–" if value is None else str(value)


def markdown(entry: dict) -> str:
    lines = [f"### {entry['title']}", ""]
    left_out = [f"Left out: {'; '.join(entry['left_out'])}.", ""] if entry["left_out"] else []
    verdicts = [*(f"- {verdict}" for verdict in entry["verdicts"]), ""] if entry["verdicts"] else []
    if not entry["rows"]:
        return "\n".join(lines + [f"Not run yet: {', '.join(entry['not_run_yet'])}.", ""] + left_out + verdicts)
    common = {row["group"]: row for row in entry["rows_common_seeds"]}
    extra = not entry["same_seeds"] and entry["common_seeds"]
    header = ["group", "seeds", "iterations", "first 0.5", "first 0.8", "first 0.9", "final"]
    header += [f"first 0.8, seeds {', '.join(map(str, entry['common_seeds']))}"] if extra else []
    header += ["each run: first 0.8 (stop)"] + (["paper"] if entry["paper"] else [])
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in entry["rows"]:
        by = f"not by {row['iterations']}"
        runs = ", ".join(f"s{run['seed']} {run['first_0.8'] or by} ({_cell(run['stop_iteration'])})"
                         for run in row["runs"])
        cells = [row["group"], ", ".join(map(str, row["seeds"])), row["iterations"],
                 *(row[f"first_{t}"] or by for t in ("0.5", "0.8", "0.9")), _cell(row["final"])]
        cells += [common[row["group"]]["first_0.8"] or by] if extra else []
        cells += [runs] + ([entry["paper"].get(row["group"], "")] if entry["paper"] else [])
        lines.append("| " + " | ".join(map(str, cells)) + " |")
    for label in entry["not_run_yet"]:
        cells = [label, "not run yet"] + [""] * (len(header) - 3) + [entry["paper"].get(label, "")] \
            if entry["paper"] else [label, "not run yet"] + [""] * (len(header) - 2)
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    if any(len(run_row["runs"]) and max(r["iterations"] for r in run_row["runs"]) > run_row["iterations"]
           for run_row in entry["rows"]):
        lines += ["A group's median is read over the iterations all its runs completed (its \"iterations\").", ""]
    lines += left_out + verdicts
    if entry["figure"] is not None:
        lines.append(f"![{entry['title']}]({entry['picture']})\n")
    return "\n".join(lines)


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
        tables.append(markdown(entry))
        entries.append({k: v for k, v in entry.items() if k != "figure"})
    (out / f"{name}.json").write_text(json.dumps(entries, indent=1) + "\n")
    print(f"wrote {out / name}.json")
    if readme:
        try:
            replace_between_markers(results / page.readme, page.start, page.end, "\n".join(tables))
        except ValueError as error:
            raise SystemExit(f"result_pages: {error}") from None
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
